// scripts/setup.sh, the set-up step of `make test` / `make reproduce` (README "The two commands").
#include <gtest/gtest.h>

#include "run_command.h"

namespace spm::test {
namespace {

const std::string kSetup = std::string(SPM_SOURCE_DIR) + "/scripts/setup.sh";

TEST(SetupScript, DoesNothingWhenEveryPackageIsInstalled) {
  const auto dir = FreshTempDir("setup_ok");
  // coreutils is on every Debian machine.
  const auto r = RunCommand("bash " + kSetup + " coreutils", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(SetupScript, NotRootPrintsTheExactAptLineAndExitsTwo) {
  const auto dir = FreshTempDir("setup_notroot");
  const auto r = RunCommand("SPM_SETUP_NOT_ROOT=1 bash " + kSetup +
                                " coreutils spmtrack-no-such-package-a spmtrack-no-such-package-b", dir);
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_EQ(r.ErrLines()[0],
            "setup: error: missing Debian packages, run as root: apt-get install -y "
            "spmtrack-no-such-package-a spmtrack-no-such-package-b");
}

// The installed packages are found by one dpkg-query: a name that is only a prefix of an
// installed one (coreutil of coreutils) is still missing.
TEST(SetupScript, APrefixOfAnInstalledPackageIsStillMissing) {
  const auto dir = FreshTempDir("setup_prefix");
  const auto r = RunCommand("SPM_SETUP_NOT_ROOT=1 bash " + kSetup + " coreutils coreutil", dir);
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_EQ(r.ErrLines()[0], "setup: error: missing Debian packages, run as root: apt-get install -y coreutil");
}

}  // namespace
}  // namespace spm::test
