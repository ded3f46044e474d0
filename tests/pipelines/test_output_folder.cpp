// An output folder always holds one whole run (issue 16): the manifest in results.json (SHA-256
// against the FIPS 180-2 test vectors), readers that name a stale or missing file, and runs of
// spm-ident (afm_z_frf study) that fail on a full disk, beyond `ulimit -f`, on a read-only
// folder, under SIGTERM at any moment, or run four at a time: after each the folder holds the
// previous whole run (or nothing) and no temporary file. Mount-based cases run inside
// `unshare -m` (the mount dies with the namespace) and are skipped, with a message, where
// mounting is not allowed.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "run_command.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/run_manifest.h"
#include "spm/sim/errors.h"

extern char** environ;

namespace spm::test {
namespace {

namespace fs = std::filesystem;

std::string IdentCommand(const fs::path& out, int order, const std::string& extra = "") {
  return StageBinary("spm-ident") + " --config " + SPM_SOURCE_DIR + "/studies/afm_z_frf/ident.toml --quiet" +
         " --set ident.order=" + std::to_string(order) + " " + extra + " --out " + out.string();
}

// name -> content of every file in `dir` except the lock file.
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name != pipeline::kLockFileName) files[name] = ReadText(e.path());
  }
  return files;
}

std::vector<std::string> TempFiles(const fs::path& dir) {
  std::vector<std::string> temps;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp.") != std::string::npos) temps.push_back(name);
  }
  return temps;
}

int OrderOf(const fs::path& dir) {
  std::ifstream in(dir / "results.json");
  const auto j = nlohmann::json::parse(in);
  return j["config"]["ident"]["order"].get<int>();
}

// The folder holds one whole run (its manifest verifies) of the given order, and no temporary file.
void ExpectWholeRun(const fs::path& dir, int order) {
  ASSERT_TRUE(fs::is_regular_file(dir / "results.json")) << dir;
  EXPECT_NO_THROW(pipeline::VerifyRunFolder(dir.string()));
  EXPECT_EQ(OrderOf(dir), order);
  EXPECT_TRUE(TempFiles(dir).empty()) << TempFiles(dir).front();
}

bool MountingAllowed() {
  static const bool allowed = std::system("unshare -m --propagation private true >/dev/null 2>&1") == 0;
  return allowed;
}

// Runs `script` (sh) inside a private mount namespace; $1 is `dir`.
int RunInMountNamespace(const std::string& script, const fs::path& dir, const fs::path& scratch) {
  const fs::path file = scratch / "ns.sh";
  std::ofstream(file) << script;
  return RunCommand("unshare -m --propagation private sh " + file.string() + " " + dir.string(), scratch).exit_code;
}

// Starts `command` (through sh, exec'd so the pid is the stage's; stdout and, unless the command
// redirects it, stderr to /dev/null); returns its pid.
pid_t Spawn(const std::string& command) {
  const std::string line =
      "exec " + command + " >/dev/null" + (command.find("2>") == std::string::npos ? " 2>&1" : "");
  const char* argv[] = {"/bin/sh", "-c", line.c_str(), nullptr};
  pid_t pid = -1;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) != 0) return -1;
  return pid;
}

int ExitCodeOf(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(Sha256, MatchesTheFips180TestVectors) {
  // FIPS 180-2, Appendix B.1 and B.2; the empty message from NIST's SHA examples.
  EXPECT_EQ(pipeline::Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(pipeline::Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(pipeline::Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(RunManifest, ResultsJsonListsEveryOtherFileWithItsSizeAndDigest) {
  const auto scratch = FreshTempDir("manifest");
  const fs::path out = scratch / "out";
  ASSERT_EQ(RunCommand(IdentCommand(out, 16), scratch).exit_code, 0);
  std::ifstream in(out / "results.json");
  const auto j = nlohmann::json::parse(in);
  const auto entries = pipeline::ManifestFromJson(j, "results.json");
  auto files = Snapshot(out);
  files.erase("results.json");
  ASSERT_EQ(entries.size(), files.size());
  ASSERT_FALSE(entries.empty());
  for (const auto& e : entries) {
    ASSERT_TRUE(files.count(e.name)) << e.name;
    EXPECT_EQ(e.bytes, files[e.name].size()) << e.name;
    EXPECT_EQ(e.sha256, pipeline::Sha256Hex(files[e.name])) << e.name;
  }
  fs::remove_all(scratch);
}

TEST(RunManifest, ReadersNameAFileChangedOrRemovedAfterTheRun) {
  const auto scratch = FreshTempDir("stale");
  const fs::path out = scratch / "out";
  ASSERT_EQ(RunCommand(IdentCommand(out, 16), scratch).exit_code, 0);
  const fs::path csv = out / "bode_overlay.csv";
  ASSERT_TRUE(fs::exists(csv));
  EXPECT_NO_THROW(pipeline::ReadRunFile(csv.string()));
  std::ofstream(csv, std::ios::app) << "1,2,3\n";  // another run's (or a hand-edited) file
  try {
    pipeline::ReadRunFile(csv.string());
    ADD_FAILURE() << "a changed file was read";
  } catch (const InputError& e) {
    EXPECT_NE(e.What().find("stale"), std::string::npos) << e.what();
  }
  fs::remove(csv);
  try {
    pipeline::VerifyRunFolder(out.string());
    ADD_FAILURE() << "a missing file was not named";
  } catch (const InputError& e) {
    EXPECT_NE(e.What().find("missing"), std::string::npos) << e.what();
    EXPECT_NE(e.Where().find("bode_overlay.csv"), std::string::npos) << e.what();
  }
  // A CSV with no results.json beside it is read as it is.
  const fs::path loose = scratch / "loose.csv";
  std::ofstream(loose) << "a,b\n1,2\n";
  EXPECT_EQ(pipeline::ReadRunFile(loose.string()), "a,b\n1,2\n");
  fs::remove_all(scratch);
}

TEST(OutputFolder, AFullDiskExitsThreeAndLeavesThePreviousRunWhole) {
  if (!MountingAllowed()) GTEST_SKIP() << "mounting a tmpfs inside unshare -m is not allowed here";
  const auto scratch = FreshTempDir("disk_full");
  const fs::path out = scratch / "out";
  const fs::path copy = scratch / "after";
  // A 256 kB tmpfs: the first run fits; then a filler leaves 8 kB, less than the second run needs.
  const std::string script =
      "set -u\nmount -t tmpfs -o size=256k tmpfs \"$1\" || exit 90\n" + IdentCommand(out, 16) +
      " || exit 91\n"
      "avail=$(df -k --output=avail \"$1\" | tail -1)\n"
      "dd if=/dev/zero of=\"$1/filler\" bs=1k count=$((avail - 8)) 2>/dev/null\n" +
      IdentCommand(out, 14) + " 2>" + (scratch / "second.err").string() +
      "\necho $? >" + (scratch / "second.rc").string() +
      "\nrm -f \"$1/filler\"\nmkdir -p " + copy.string() + " && cp -a \"$1\"/. " + copy.string() + "\n";
  fs::create_directories(out);
  ASSERT_EQ(RunInMountNamespace(script, out, scratch), 0) << ReadText(scratch / "cmd.stderr");
  EXPECT_EQ(std::stoi(ReadText(scratch / "second.rc")), 3) << ReadText(scratch / "second.err");
  EXPECT_NE(ReadText(scratch / "second.err").find("No space left on device"), std::string::npos)
      << ReadText(scratch / "second.err");
  ExpectWholeRun(copy, 16);
  fs::remove_all(scratch);
}

TEST(OutputFolder, AWriteBeyondTheFileSizeLimitExitsThreeInsteadOfDyingBySigxfsz) {
  const auto scratch = FreshTempDir("fsize");
  const fs::path out = scratch / "out";
  ASSERT_EQ(RunCommand(IdentCommand(out, 16), scratch).exit_code, 0);
  // 8 blocks of 512 bytes (dash's unit): bode_overlay.csv is larger.
  const auto r = RunCommand("sh -c 'ulimit -f 8; exec " + IdentCommand(out, 14) + "'", scratch);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  ExpectWholeRun(out, 16);
  fs::remove_all(scratch);
}

TEST(OutputFolder, AReadOnlyFolderExitsThreeAndIsLeftAsItWas) {
  if (!MountingAllowed()) GTEST_SKIP() << "a read-only bind mount needs unshare -m (root ignores chmod)";
  const auto scratch = FreshTempDir("read_only");
  const fs::path out = scratch / "out";
  ASSERT_EQ(RunCommand(IdentCommand(out, 16), scratch).exit_code, 0);
  const auto before = Snapshot(out);
  const std::string script = "mount --bind \"$1\" \"$1\" && mount -o remount,bind,ro \"$1\" || exit 90\n" +
                             IdentCommand(out, 14) + " 2>" + (scratch / "ro.err").string() + "\necho $? >" +
                             (scratch / "ro.rc").string() + "\n";
  ASSERT_EQ(RunInMountNamespace(script, out, scratch), 0) << ReadText(scratch / "cmd.stderr");
  EXPECT_EQ(std::stoi(ReadText(scratch / "ro.rc")), 3) << ReadText(scratch / "ro.err");
  EXPECT_NE(ReadText(scratch / "ro.err").find("Read-only file system"), std::string::npos) << ReadText(scratch / "ro.err");
  EXPECT_EQ(Snapshot(out), before);
  ExpectWholeRun(out, 16);
  fs::remove_all(scratch);
}

TEST(OutputFolder, SigtermAtAnyMomentLeavesThePreviousRunOrTheNewOneWhole) {
  const auto scratch = FreshTempDir("sigterm");
  const fs::path out = scratch / "out";
  ASSERT_EQ(RunCommand(IdentCommand(out, 16), scratch).exit_code, 0);
  int on_disk = 16;
  // Delays that sweep a run of about a second (start-up, computing, writing), fixed for reruns.
  const std::vector<int> delays_ms = {0, 5, 30, 120, 250, 400, 550, 700, 850, 1000, 1300};
  for (size_t i = 0; i < delays_ms.size(); ++i) {
    const int order = i % 2 == 0 ? 14 : 16;
    const pid_t pid = Spawn(IdentCommand(out, order));
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(delays_ms[i]));
    ::kill(pid, SIGTERM);
    const int code = ExitCodeOf(pid);
    SCOPED_TRACE("SIGTERM after " + std::to_string(delays_ms[i]) + " ms, exit " + std::to_string(code));
    EXPECT_TRUE(code == 0 || code == 3 || code == 128 + SIGTERM) << code;
    if (code == 0) on_disk = order;
    ExpectWholeRun(out, on_disk);
  }
  fs::remove_all(scratch);
}

TEST(OutputFolder, FourConcurrentRunsLeaveOneWholeRunAndTheOthersNameTheLockHolder) {
  const auto scratch = FreshTempDir("concurrent");
  const fs::path out = scratch / "out";
  for (const std::string wait : {"0", "120"}) {
    std::vector<pid_t> pids;
    const std::vector<int> orders = {12, 14, 16, 18};
    for (size_t k = 0; k < orders.size(); ++k) {
      pids.push_back(Spawn(IdentCommand(out, orders[k], "--lock-wait-s " + wait) + " 2>" +
                           (scratch / ("run" + std::to_string(k) + ".err")).string()));
    }
    std::vector<int> succeeded;
    for (size_t k = 0; k < pids.size(); ++k) {
      const int code = ExitCodeOf(pids[k]);
      const std::string err = ReadText(scratch / ("run" + std::to_string(k) + ".err"));
      if (code == 0) {
        succeeded.push_back(orders[k]);
      } else {
        EXPECT_EQ(code, 3) << err;
        EXPECT_NE(err.find("locked by another run"), std::string::npos) << err;
        EXPECT_NE(err.find("pid "), std::string::npos) << err;
      }
    }
    SCOPED_TRACE("--lock-wait-s " + wait);
    ASSERT_FALSE(succeeded.empty());
    if (wait != "0") EXPECT_EQ(succeeded.size(), orders.size());
    const int final_order = OrderOf(out);
    EXPECT_NE(std::find(succeeded.begin(), succeeded.end(), final_order), succeeded.end());
    ExpectWholeRun(out, final_order);
  }
  fs::remove_all(scratch);
}

TEST(OutputFolder, TemporaryFilesOfAKilledRunAreRemovedByTheNextRun) {
  const auto scratch = FreshTempDir("orphans");
  const fs::path out = scratch / "out";
  ASSERT_EQ(RunCommand(IdentCommand(out, 16), scratch).exit_code, 0);
  const pid_t dead = Spawn("true");
  ExitCodeOf(dead);  // reaped: its pid names no process now
  const fs::path orphan = out / ("bode_overlay.csv.tmp." + std::to_string(dead));
  std::ofstream(orphan) << "half a file";
  ASSERT_EQ(RunCommand(IdentCommand(out, 14), scratch).exit_code, 0);
  EXPECT_FALSE(fs::exists(orphan));
  ExpectWholeRun(out, 14);
  fs::remove_all(scratch);
}

TEST(OutputFolder, FilesOfThePreviousRunThatThisRunDoesNotWriteAreRemoved) {
  const auto scratch = FreshTempDir("leftover");
  const fs::path out = scratch / "out";
  ASSERT_EQ(RunCommand(IdentCommand(out, 16), scratch).exit_code, 0);
  {
    pipeline::OutputDir dir(out.string());
    dir.AddFile("only_this_run.csv", "a\n1\n");
    dir.Commit(nlohmann::ordered_json{{"stage", "test"}});
  }
  const auto files = Snapshot(out);
  EXPECT_EQ(files.size(), 2u);  // results.json and only_this_run.csv
  EXPECT_TRUE(files.count("only_this_run.csv"));
  EXPECT_NO_THROW(pipeline::VerifyRunFolder(out.string()));
  fs::remove_all(scratch);
}

TEST(OutputFolder, ARunThatFailsBeforeCommitRemovesTheFolderItCreated) {
  const auto scratch = FreshTempDir("no_commit");
  const fs::path out = scratch / "new";
  {
    pipeline::OutputDir dir(out.string());
    dir.AddFile("x.csv", "1\n");
    EXPECT_TRUE(fs::is_directory(out));  // created and locked while the run works
  }
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(scratch);
}

}  // namespace
}  // namespace spm::test
