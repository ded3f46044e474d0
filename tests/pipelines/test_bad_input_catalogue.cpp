// The bad-input catalogue (issue "Reliability", part 1): every stage executable run on what a
// user can get wrong. Each row says what the user did, the command, the exit code the
// conventions prescribe (2 bad input, 1 numerical/feasibility failure, 3 the environment) and a fragment of the
// one stderr line `spm-<stage>: error: <what>, <where>, <value>`. For every row the test also
// asserts that --out holds no new or partial file. README "Troubleshooting" lists the messages.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "run_command.h"

namespace spm::test {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  std::string path;  ///< relative to the row's scratch folder
  std::string text;
};

struct BadInput {
  std::string name;                ///< test name (a sentence in CamelCase)
  std::string user_error;          ///< what the user did wrong
  std::string command;             ///< {bin} {src} {data} {dir} are substituted; --out is appended
  std::vector<Fixture> fixtures;   ///< files written before the run
  int exit_code;                   ///< 2 bad input, 1 numerical or feasibility failure, 3 the environment
  std::string needle;              ///< must appear in the one error line
  bool needs_mount = false;        ///< runs a mount inside `unshare -m`: skipped where that is not allowed
};

// Study configs the rows start from (each row changes one thing with --set or a fixture).
#define MODEL "{bin}/spm-preview model --config {src}/studies/stm_model/model.toml --quiet"
#define ANALYZE "{bin}/spm-preview analyze --config {src}/studies/stm_preview/preview.toml --quiet"
#define IDENT "{bin}/spm-ident --config {src}/studies/afm_z_frf/ident.toml --quiet"
#define IMAGE "{bin}/spm-image --config {src}/studies/stm_preview/image.toml --quiet"
#define RC "{bin}/spm-rc --config {src}/studies/afm_rc/rc.toml --quiet"
#define LQR "{bin}/spm-lqr run --config {src}/studies/afm_clqr/lqr.toml --quiet"
// spm-lqr with G_1 given as the model object {dir}/g1.json (ident.model_file, no results key).
#define LQR_MODEL LQR " --set ident.model_file={dir}/g1.json --set 'ident.model_key=\"\"'"
#define AFM_IMAGE "{bin}/spm-image afm --config {src}/studies/afm_rc/image.toml --quiet --set 'afm_image.controllers=[\"pid\"]'"
#define AFM_HEADER "t_s,x_ref_um,x_pid_um\n"
#define FRF_HEADER "freq_hz,re,im,coherence\n"
#define REAL_MAT "{data}/real/afm_z_axis_frf_long.mat"

// spm-rc on a given plant: a config without the surrogate's pole/zero keys, the design model from
// {dir}/g.json (a bare model object), the paper targets that Table 1 needs.
#define RC_GIVEN "{bin}/spm-rc --config {dir}/rc.toml --quiet"
#define RC_TARGETS_TOML \
  "[calibration.targets]\n" \
  "crossover_m2_0_hz = 486.0\ncrossover_m2_7_hz = 2000.0\ncrossover_peak_m2 = 9\npid_emax_1hz_pct = 1.48\n" \
  "pid_emax_25hz_pct = 10.7\ntable1_m2 = [0]\ntable1_cutoff_hz = [250.0]\ntable1_stable = [1]\n" \
  "table1_krc = 0.4\ntable1_scan_hz = 25.0\n"
#define RC_GIVEN_TOML "[plant]\nmodel_file = \"g.json\"\nmodel_key = \"\"\nsample_time_s = 1e-4\n" RC_TARGETS_TOML
// `spm-rc experiment` on the study; a config with the surrogate's default [plant] and the
// targets (the same as RC_GIVEN's), without [experiment].
#define RC_EXPERIMENT "{bin}/spm-rc experiment --config {src}/studies/afm_rc/rc.toml --quiet"
#define RC_SURROGATE_TOML "[plant]\nsample_time_s = 1e-4\n" RC_TARGETS_TOML
// A continuous second-order model (1 kHz, zeta 0.2, DC gain 0.32; s in rad/s).
#define RC_GIVEN_MODEL "{\"a\": [[0, 1], [-39478417.6, -2513.27]], \"b\": [[0], [12633093.6]], \"c\": [[1, 0]], \"d\": [[0]], \"ts_s\": 0}"

// Wrappers that run the stage command (their arguments, ending in --out DIR) on a folder that is
// a 8 kB tmpfs (disk full) or a read-only bind mount, inside a private mount namespace.
#define TINY_DISK_SH \
  "for last; do :; done\nmkdir -p \"$last\"\n" \
  "exec unshare -m --propagation private sh -c 'mount -t tmpfs -o size=8k tmpfs \"$0\" && exec \"$@\"' \"$last\" \"$@\"\n"
#define READ_ONLY_SH \
  "for last; do :; done\nmkdir -p \"$last\"\n" \
  "exec unshare -m --propagation private sh -c 'mount --bind \"$0\" \"$0\" && mount -o remount,bind,ro \"$0\" && " \
  "exec \"$@\"' \"$last\" \"$@\"\n"
// A results.json that lists a file with another size and digest than the one beside it.
#define STALE_MANIFEST \
  "{\"stage\": \"spm-preview\", \"files\": [{\"name\": \"t.csv\", \"bytes\": 4, \"sha256\": " \
  "\"0000000000000000000000000000000000000000000000000000000000000000\"}]}"

// A Level-5 MAT-file header (version 0x0100, little-endian mark "IM") and one miCOMPRESSED
// element tag that declares 4096 bytes of which 8 are present: a file cut off by a copy.
std::string TruncatedMat() {
  std::string file(124, ' ');
  file.replace(0, 19, "MATLAB 5.0 MAT-file");
  file += std::string("\x00\x01IM", 4);
  file += std::string("\x0f\x00\x00\x00\x00\x10\x00\x00", 8);  // type 15, 4096 bytes
  file += std::string("\x78\x9c\x00\x00\x00\x00\x00\x00", 8);
  return file;
}

// A model object of the conventions (G_1 for ident.model_file), by default at the 25 kHz of the
// afm_clqr surrogate and without feedthrough.
std::string ModelJson(const std::string& a, const std::string& b, const std::string& c,
                      const std::string& d = "[[0.0]]", const std::string& ts_s = "4e-05") {
  return "{\"a\": " + a + ", \"b\": " + b + ", \"c\": " + c + ", \"d\": " + d + ", \"ts_s\": " + ts_s + "}";
}

const std::vector<BadInput>& Catalogue() {
  static const std::vector<BadInput> rows = {
      // ---- the common command line and config (any stage) ----
      {"MalformedTomlNamesItsLine", "wrote a TOML table header without its closing bracket",
       "{bin}/spm-preview model --config {dir}/bad.toml", {{"bad.toml", "[bode\npoints = 3\n"}}, 2,
       "malformed TOML"},
      {"AMissingConfigFile", "gave a --config path that does not exist",
       "{bin}/spm-preview model --config {dir}/nope.toml", {}, 2, "cannot read config file"},
      {"AnEmptyConfigHasNoModel", "gave an empty TOML file", "{bin}/spm-preview model --config {dir}/empty.toml",
       {{"empty.toml", ""}}, 2, "no model given"},
      {"AnUnknownKeyInTheFile", "misspelled a key in the TOML file",
       "{bin}/spm-preview model --config {dir}/typo.toml",
       {{"typo.toml", "[model.x]\ngain = 1.0\npoles = [[-1.0, 0.0]]\n[bode]\npoints = 10\npoinst = 3\n"}}, 2,
       "unknown key"},
      {"AnUnknownKeyInSet", "misspelled a key in --set", MODEL " --set bode.pionts=3", {}, 2, "unknown key"},
      {"ASetWithoutEquals", "wrote --set KEY without =VALUE", MODEL " --set bode.points", {}, 2,
       "malformed override"},
      {"AStringWhereANumberBelongs", "set an integer key to a word", MODEL " --set bode.points='\"many\"'", {}, 2,
       "wrong type"},
      {"AValueOutOfRange", "asked for fewer than two frequency points", MODEL " --set bode.points=0", {}, 2,
       "Violated constraint: points >= 2"},
      {"ANaNValue", "set a frequency to nan", MODEL " --set bode.w_min=nan", {}, 2, "NaN is not a valid value"},
      {"AnEmptyFrequencyRange", "gave w_max below w_min", MODEL " --set bode.w_min=10 --set bode.w_max=1", {}, 2,
       "w_max > w_min"},
      {"AnUnknownOption", "used an option no stage has", MODEL " --frobnicate", {}, 2, "bad command line"},
      {"NoOutDirectory", "forgot --out", "{bin}/spm-preview model --config {src}/studies/stm_model/model.toml --out",
       {}, 2, "bad command line"},
      {"NoSubcommand", "ran spm-preview without model or analyze",
       "{bin}/spm-preview --config {src}/studies/stm_model/model.toml", {}, 2, "subcommand is required"},
      {"ZeroThreads", "asked for zero worker threads", MODEL " --threads 0", {}, 2, "threads >= 1"},
      // ---- models given as ZPK (spm-preview) ----
      {"AZeroGain", "gave a model gain of 0", MODEL " --set model.x.gain=0", {}, 2, "gain != 0"},
      {"AComplexZeroWithoutItsConjugate", "listed 1+2i as a zero but not 1-2i",
       MODEL " --set 'model.x.zeros=[[1.0,2.0]]'", {}, 2, "--set model.x.zeros"},
      {"AZpkPairWithOneNumber", "wrote a pole as [re] instead of [re, im]", MODEL " --set 'model.x.poles=[[1.0]]'",
       {}, 2, "expected an array of [re, im] pairs"},
      {"AnImproperModel", "gave more zeros than poles",
       MODEL " --set 'model.x.zeros=[[1,1],[1,-1],[2,0],[3,0],[4,0],[5,0],[6,0]]'", {}, 2, "proper model"},
      // ---- spm-preview analyze ----
      {"ZeroRho", "set the input weight rho to 0", ANALYZE " --set weights.rho=0", {}, 2, "rho"},
      {"NegativeRho", "set rho negative", ANALYZE " --set weights.rho=-1", {}, 2, "rho"},
      {"AWeightClaimRatioOfOne", "asked the Fig. 3 weight claims for a ratio that is no claim",
       ANALYZE " --set weight_claims.ratio=1.0", {}, 2, "weight_claims.ratio"},
      {"AnIntegratorInThePlant", "gave the plant a pole at s = 0 (Assumption 1: G hyperbolic)",
       ANALYZE " --set 'model.x.poles=[[0,0],[-1,0],[-2,0],[-3,0],[-4,0],[-5,0]]'", {}, 2, "Assumption 1"},
      {"AnUndampedResonance", "moved the lightly damped pair of G_x onto the imaginary axis (Assumption 1)",
       ANALYZE " --set 'model.x.poles=[[0,31.326],[0,-31.326],[-0.857,24.570],[-0.857,-24.570],"
       "[-7.263,0],[-3.198,0]]'", {}, 2, "Assumption 1"},
      {"AZeroOnTheImaginaryAxis", "moved a zero pair of G_y onto the imaginary axis (Assumption 1)",
       ANALYZE " --set 'model.y.zeros=[[0,26.6719],[0,-26.6719],[44.825,63.1009],[44.825,-63.1009]]'", {}, 2,
       "Assumption 1"},
      {"ANegativeCasePreviewTime", "listed a negative preview time among the Fig. 7 cases",
       ANALYZE " --set 'preview.cases_ms=[4.0,-0.26]'", {}, 2, "cases_ms"},
      {"AScanRateTheSampleGridCannotResolve", "asked for a 1 GHz raster", ANALYZE " --set trajectory.scan_rate_hz=1e9",
       {}, 2, "scan_rate_hz"},
      {"ANegativePreviewTime", "asked for a preview time of -1 ms", ANALYZE " --set 'preview.tp_ms=[-1]'", {}, 2,
       "tp_ms"},
      {"AnInvertedRhoRange", "gave the root locus rho_min above rho_max",
       ANALYZE " --set root_locus.rho_min=10 --set root_locus.rho_max=1", {}, 2, "rho_max > rho_min"},
      {"ANegativeRootLocusThreadCount", "gave the root locus -1 worker threads",
       ANALYZE " --set root_locus.threads=-1", {}, 2, "threads >= 0"},
      {"AForwardFractionAboveOne", "gave the raster a forward fraction of 1.5",
       ANALYZE " --set trajectory.forward_fraction=1.5", {}, 2, "forward_fraction"},
      {"ANegativeLemma7Epsilon", "gave a negative accuracy epsilon", ANALYZE " --set preview.epsilon=-1", {}, 2,
       "epsilon > 0"},
      // ---- spm-ident: FRF files ----
      {"NaNInTheFrf", "left a NaN in the FRF CSV", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3.08,0.12,0.99\n20,nan,0.17,0.99\n"}}, 2, "line 3"},
      {"InfInTheFrf", "left an Inf in the FRF CSV", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3.08,0.12,0.99\n20,-3.0,inf,0.99\n"}}, 2, "f.csv"},
      {"NonIncreasingFrequencies", "sorted the FRF rows wrongly", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3.08,0.12,0.99\n40,-3.0,0.3,0.99\n20,-3.05,0.17,0.99\n"}}, 2, "f.csv"},
      {"AnFrfWithMoreRowsThanTheLimit", "gave an FRF with more rows than frf.max_points (a raw time series, say)",
       IDENT " --set frf.max_points=2 --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3.08,0.12,0.99\n20,-3.0,0.3,0.99\n30,-3.05,0.17,0.99\n"}}, 2,
       "more FRF points than the limit"},
      {"AMatFileLargerThanTheLimit", "gave a .mat larger than frf.max_file_mib",
       IDENT " --set frf.file=" REAL_MAT " --set frf.max_file_mib=0.001", {}, 2, "FRF file larger than the limit"},
      {"RepeatedFrequencyUnderTheStrictPolicy", "measured 10 Hz twice with frf.duplicates = error",
       IDENT " --set frf.duplicates=error --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3.08,0.12,0.99\n10,-3.0,0.3,0.99\n20,-3.05,0.17,0.99\n"}}, 2, "f.csv"},
      {"AnUnknownDuplicatesPolicy", "set frf.duplicates to a word it does not know", IDENT " --set frf.duplicates=maybe",
       {}, 2, "--set frf.duplicates"},
      {"AMissingImColumn", "exported only freq_hz and re", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", "freq_hz,re\n10,-3.08\n20,-3.05\n"}}, 2, "im"},
      {"AnEmptyCsv", "gave an empty CSV file", IDENT " --set frf.file={dir}/f.csv", {{"f.csv", ""}}, 2, "f.csv"},
      {"AHeaderOnlyCsv", "gave a CSV with the header and no rows", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER}}, 2, "no data rows"},
      {"AGarbledCsv", "gave a binary file as the CSV", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", "\x01\x02\xff\xfe garbage\n\x03"}}, 2, "missing column freq_hz"},
      {"ATruncatedCsvRow", "gave a CSV whose last row was cut off", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3,0.1,0.9\n20,-3\n"}}, 2, "expected 4 fields"},
      {"ANonNumericCell", "left a word in a number column", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3,0.1,0.9\n20,abc,0.1,0.9\n"}}, 2, "not a number"},
      {"ANegativeFrequency", "gave a negative frequency", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "-10,-3,0.1,0.9\n20,-3,0.1,0.9\n"}}, 2, "negative frequency"},
      {"ACoherenceAboveOne", "gave a coherence of 1.5", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3,0.1,1.5\n20,-3,0.1,0.9\n"}}, 2, "coherence outside [0, 1]"},
      {"AMissingFrfFile", "named an FRF file that does not exist", IDENT " --set frf.file=/nonexistent/frf.csv", {},
       2, "/nonexistent/frf.csv"},
      {"AFrequencyAboveNyquist", "gave the wrong sample time (1 ms for 25 kHz data)", IDENT " --set frf.ts_s=1e-3",
       {}, 2, "above Nyquist"},
      // ---- spm-ident: .mat files ----
      {"AMatFileThatIsNotMat", "gave a text file renamed to .mat", IDENT " --set frf.file={dir}/f.mat",
       {{"f.mat", "\x01\x02\xff\xfe garbage\n"}}, 2, "not a MAT-file"},
      {"ATruncatedMatFile", "copied only the beginning of a .mat file", IDENT " --set frf.file={dir}/f.mat",
       {{"f.mat", TruncatedMat()}}, 2, "truncated .mat file"},
      {"AMissingMatField", "named a .mat field that is not there",
       IDENT " --set frf.file=" REAL_MAT " --set frf.frf_field=G_missing", {}, 2, "G_missing"},
      {"AMissingMatStruct", "named a struct path that is not in the .mat",
       IDENT " --set frf.file=" REAL_MAT " --set frf.mat_path=modelFit.nothere", {}, 2, "fields present"},
      {"AMatFieldOfTheWrongKind", "swapped the frequency and FRF field names",
       IDENT " --set frf.file=" REAL_MAT " --set frf.frf_field=freq_s --set frf.freq_field=G_frf", {}, 2,
       "field is complex, expected real"},
      // ---- spm-ident: identification settings ----
      {"TooFewPointsForTheOrder", "asked for 16 states from 4 FRF points", IDENT " --set frf.file={dir}/f.csv",
       {{"f.csv", FRF_HEADER "10,-3.08,0.12,0.99\n20,-3.05,0.17,0.99\n40,-3.0,0.3,0.99\n80,-2.9,0.5,0.99\n"}}, 2,
       "fewer FRF values"},
      {"AHankelTheDataCannotFill", "asked for a 100000 x 100000 Hankel matrix from 4096 Markov parameters",
       IDENT " --set ident.hankel_rows=100000 --set ident.hankel_cols=100000 --set ident.fft_length=4096", {}, 2,
       "ident."},
      {"AnOrderAboveTheHankelRank", "asked for 400 states from a 100 x 100 Hankel matrix",
       IDENT " --set ident.order=400 --set ident.hankel_rows=100 --set ident.hankel_cols=100", {}, 2, "order"},
      {"APartialSvdWithTheEnergyCriterion", "asked for the partial Hankel SVD with the energy criterion (it sums every sigma)",
       IDENT " --set ident.svd=partial --set ident.order=0 --set ident.order_criterion=energy", {}, 2,
       "svd = \"partial\" needs order > 0 or order_criterion = \"gap\""},
      {"ANegativeDelay", "gave a delay of -1 sample", IDENT " --set ident.delay_samples=-1", {}, 2,
       "ident.delay_samples"},
      {"ANegativeSampleTime", "gave a negative sample time", IDENT " --set frf.ts_s=-4e-5", {}, 2, "frf.ts_s"},
      {"AnUnknownDelayMode", "set ident.mode to a word it does not know", IDENT " --set ident.mode=guess", {}, 2,
       "unknown value, expected known or estimate"},
      {"AnEnumOptionGivenAsANumber", "gave the ERA interpolation as a number instead of its name",
       IDENT " --set ident.interpolation=3", {}, 2, "wrong type, expected a string (mag_phase or re_im), --set ident.interpolation"},
      {"AnInvertedFitBand", "gave the fit band high edge first", IDENT " --set 'fit.band_hz=[5000.0,10.0]'", {}, 2,
       "band_hz"},
      // ---- spm-image ----
      {"AMissingTrajectoryFile", "ran spm-image before the preview stage",
       IMAGE " --set image.trajectories=/nonexistent.csv", {}, 2, "cannot read trajectory file"},
      {"ATrajectoryWithoutTime", "gave a trajectory CSV without the t_ms column",
       IMAGE " --set image.trajectories={dir}/t.csv", {{"t.csv", "a,b\n1,2\n"}}, 2, "missing column"},
      {"AMethodNotInTheTrajectories", "asked for a method the preview run did not write",
       IMAGE " --set 'image.methods=[\"nope\"]' --set image.trajectories={dir}/t.csv",
       {{"t.csv", "t_ms,x_des_angstrom,y_des_angstrom,x_dc_gain_angstrom,y_dc_gain_angstrom\n0,0,0,0,0\n1,1,1,1,1\n"}},
       2, "x_nope_angstrom"},
      {"AnUnknownSurfaceModel", "asked for a surface model that does not exist",
       IMAGE " --set image.surface.model=cone", {}, 2, "gaussian or tunneling"},
      {"ANegativeLatticeSpacing", "gave a negative lattice spacing",
       IMAGE " --set image.surface.lattice_spacing_angstrom=-1", {}, 2, "lattice_spacing_angstrom > 0"},
      {"TooFewPixels", "asked for a 0-pixel image", IMAGE " --set image.grid.pixels_x=0", {}, 2, "pixels_x >= 8"},
      {"ATrajectoryFileOfAnotherRun", "pointed spm-image at a CSV that is not the one its run's results.json lists",
       IMAGE " --set image.trajectories={dir}/run/t.csv", {{"run/results.json", STALE_MANIFEST}, {"run/t.csv", "a,b\n1,2\n"}},
       2, "not part of the run"},
      // ---- spm-image afm ----
      {"AnAfmTrajectoryWithAWrongHeader", "gave spm-image afm a trajectory file without x_ref_um",
       AFM_IMAGE " --set afm_image.trajectories={dir}/t.csv", {{"t.csv", "t_s,x_um\n0,0\n1e-4,0.1\n"}}, 2,
       "unexpected header"},
      {"AnAfmTrajectoryWithNonUniformTime", "gave a trajectory whose time step changes",
       AFM_IMAGE " --set afm_image.trajectories={dir}/t.csv",
       {{"t.csv", AFM_HEADER "0,0,0\n1e-4,1,1\n3e-4,2,2\n4e-4,3,3\n"}}, 2, "uniform time step"},
      {"AnAfmTrajectoryTooShortForTheImage", "gave 4 samples for a 200-line image",
       AFM_IMAGE " --set afm_image.trajectories={dir}/t.csv",
       {{"t.csv", AFM_HEADER "0,0,0\n1e-4,1,1\n2e-4,2,2\n3e-4,3,3\n"}}, 2, "too few rows"},
      // ---- spm-rc (Aridogan et al.) ----
      {"AScanPeriodThatIsNotWholeSamples", "asked for a 30 Hz scan at 10 kHz (333.3 samples per period)",
       RC " --set 'tracking.scan_hz=[30.0]'", {}, 2, "tracking.scan_hz"},
      {"AQCutoffAtNyquist", "put the Q-filter cutoff at 5 kHz with 10 kHz sampling", RC " --set rc.q_cutoff_hz=5000.0",
       {}, 2, "rc.q_cutoff_hz"},
      {"PhaseLeadsLongerThanAPeriod", "asked for m1 + m2 = 400 leads with N = 400 samples per period",
       RC " --set rc.m1=399 --set rc.m2=1", {}, 2, "m1 + m2 < N"},
      {"AZeroRcGain", "set the RC gain krc to 0", RC " --set rc.krc=0.0", {}, 2, "rc.krc"},
      {"AnUnstablePidLoop", "gave PID gains that destabilise the plant (Assumption 2)", RC " --set pid.kp=30.0", {},
       2, "Assumption 2"},
      {"AShardIndexOutOfRange", "asked for shard 4 of 4 (shards count from 0)", RC " --shard 4/4", {}, 2, "--shard"},
      {"AGarbledShardSpec", "wrote --shard x", RC " --shard x", {}, 2, "--shard"},
      {"ASweepCutoffAboveNyquist", "put a sweep cutoff at 6 kHz", RC " --set 'sweep.q_cutoff_hz=[6000.0]'", {}, 2,
       "sweep.q_cutoff_hz"},
      {"AnRcConfigWithoutThePaperTargets", "left out [calibration.targets] (the paper's values have no default)",
       "{bin}/spm-rc --config {dir}/rc.toml --quiet", {{"rc.toml", "[plant]\ndc_gain = 0.32\n"}}, 2,
       "calibration.targets.crossover_m2_0_hz, nan"},
      {"AnIncompleteSetOfShardsToMerge", "merged shard 0 of 2 without shard 1",
       "{bin}/spm-rc merge --quiet {dir}/shard0", {{"shard0/results.json", "{}"}}, 2, "shard"},
      {"AShardSweepCsvWithoutAColumn", "merged a shard whose sweep.csv has lost its e_max_pct column",
       "{bin}/spm-rc merge --quiet {dir}/shard0",
       {{"shard0/results.json", "{\"shard\": {\"index\": 0, \"count\": 1, \"grid_points\": 1}, \"config\": {}}"},
        {"shard0/sweep.csv", "index,scan_hz,q_cutoff_hz,krc,m2,m1,exact_stable,diverged,e_rms_pct\n0,25,250,0.4,0,0,1,0,1\n"}},
       2, "shard0/sweep.csv header, e_max_pct"},
      // ---- spm-lqr (Braker & Pao) ----
      {"AZeroClqrHorizon", "set the constrained-LQR horizon N to 0", LQR " --set clqr.horizon=0", {}, 2,
       "clqr.horizon"},
      {"ANegativeClqrHorizon", "set the horizon negative", LQR " --set clqr.horizon=-5", {}, 2, "clqr.horizon"},
      {"AMistypedClqrKey", "mistyped a [clqr] key", LQR " --set clqr.horizn=400", {}, 2, "unknown key, --set clqr.horizn"},
      {"AZeroSlewLimit", "set the slew-rate limit to 0 V per sample", LQR " --set actuator.slew_max_v_per_sample=0",
       {}, 2, "actuator.slew_max_v_per_sample"},
      {"AZeroObserverWeight", "set the observer weight q_scale to 0", LQR " --set observer.q_scale=0", {}, 2,
       "observer.q_scale"},
      {"ASetpointBeyondTheStroke", "asked the 100 um stage for a 150 um setpoint (infeasible QP)",
       LQR " --set 'clqr.setpoints_um=[7.0,150.0]'", {}, 1, "150"},
      {"ASaturationBelowTheSteadyStateInput", "limited the amplifier to 0.5 V, below u_ss of the 7 um setpoint",
       LQR " --set actuator.u_max_v=0.5", {}, 1, "clqr.setpoints_um[0]"},
      // ---- option enums and nested options (spm-lqr; bound before anything runs) ----
      {"AnUnknownClqrFormulation", "asked for a constrained-LQR formulation that does not exist",
       LQR " --set clqr.formulation=qp", {}, 2, "unknown value, expected sparse, dense or riccati, --set clqr.formulation, qp"},
      {"AnUnknownObserverStateWeight", "mistyped the observer's state weight",
       LQR " --set observer.state_weight=ctc", {}, 2, "unknown value, expected c_t_c or b_b_t, --set observer.state_weight"},
      {"AnUnknownNloptStart", "asked the inverse LQR to start NLopt from a point it does not know",
       LQR " --set inverse_lqr.nlopt_start=random", {}, 2, "unknown value, expected identity or ipopt"},
      {"AMistypedKeyInANestedTable", "mistyped a key of [observer.riccati]",
       LQR " --set observer.riccati.sda_toll=1e-13", {}, 2, "unknown key, --set observer.riccati.sda_toll"},
      {"ANestedOptionOutOfRange", "gave the observer's DARE a doubling tolerance of 0.5",
       LQR " --set observer.riccati.sda_tol=0.5", {}, 2, "--set observer.riccati.sda_tol, 0.5"},
      // ---- spm-lqr with a given G_1 (ident.model_file) ----
      {"AMissingModelFile", "named an ident.model_file that does not exist", LQR " --set ident.model_file={dir}/nope.json",
       {}, 2, "cannot read model file, --set ident.model_file"},
      {"AMalformedModelFile", "gave a model file cut off in the middle of a matrix", LQR_MODEL,
       {{"g1.json", "{\"a\": [[0.9]], \"b\": [[1.0]"}}, 2, "malformed JSON, --set ident.model_file"},
      {"AResultsFileWithoutTheModelKey", "pointed ident.model_file at a model object but kept model_key = model_g1",
       LQR " --set ident.model_file={dir}/g1.json", {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")}}, 2,
       "results file lacks the model, --set ident.model_file"},
      // make fuzz (model_json, 30 s) found it: nlohmann's out_of_range.406 ended as an internal error.
      {"AGivenModelWithANumberBeyondADouble", "gave a model file with a number that overflows a double", LQR_MODEL,
       {{"g1.json", "{\"a\": [[4e80601815]], \"b\": [[1]], \"c\": [[1]], \"d\": [[0]], \"ts_s\": 4e-05}"}}, 2,
       "malformed JSON, "},
      {"AGivenModelThatCannotBeConverted", "gave a G_1 at 1 kHz with a real pole at z = -0.5 (no ZOH inverse to "
       "convert it to the 25 kHz stage)", LQR_MODEL,
       {{"g1.json", ModelJson("[[-0.5]]", "[[1.0]]", "[[1.0]]", "[[0.0]]", "0.001")}}, 2,
       "no ZOH inverse (matrix logarithm not real) (converting to surrogate.sample_time_s), --set ident.model_file "
       "(D2cZoh(discrete).a)"},
      {"AGivenModelWithTwoOutputs", "gave a model with two outputs to the single-axis stage", LQR_MODEL,
       {{"g1.json", ModelJson("[[0.9, 0.0], [0.0, 0.5]]", "[[1.0], [1.0]]", "[[1.0, 0.0], [0.0, 1.0]]", "[[0.0], [0.0]]")}},
       2, "SISO model"},
      {"AGivenModelWithFeedthrough", "gave a G_1 with D = 0.5 (eq. (3): G_1 = {A, B, C, 0})", LQR_MODEL,
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]", "[[0.5]]")}}, 2, "D = 0"},
      {"AGivenModelWithAnotherDelay", "gave a G_1 with a 3-sample delay to the 9-sample stage", LQR_MODEL,
       {{"g1.json", "{\"a\": [[0.9]], \"b\": [[1.0]], \"c\": [[1.0]], \"d\": [[0.0]], \"ts_s\": 4e-05, "
                    "\"input_delay_samples\": 3}"}},
       2, "0 or surrogate.delay_samples = 9"},
      {"AGivenModelAtAnotherRateWhoseDelayRoundsToAnotherCount", "gave a G_1 at 50 kHz with 3 samples of delay "
       "(60 us: 2 samples after the conversion to 25 kHz) to the 9-sample stage", LQR_MODEL,
       {{"g1.json", "{\"a\": [[0.9]], \"b\": [[1.0]], \"c\": [[1.0]], \"d\": [[0.0]], \"ts_s\": 2e-05, "
                    "\"input_delay_samples\": 3}"}},
       2, "g1.json: input_delay_samples), 2"},
      // diag(0.9, 0.5) with B = [1; 0]: the input does not reach the mode at 0.5, so neither does
      // the III-B placement on (Phi_aug, Gamma_aug).
      {"AnUncontrollableGivenModel", "gave a G_1 whose input does not reach the mode at z = 0.5", LQR_MODEL,
       {{"g1.json", ModelJson("[[0.9, 0.0], [0.0, 0.5]]", "[[1.0], [0.0]]", "[[1.0, 1.0]]")}}, 2,
       "not controllable (PBH test), --set ident.model_file"},
      // C = [1 0]: the stable mode at 0.5 is unseen (the DARE would still have a solution).
      {"AnUnobservableGivenModel", "gave a G_1 whose output does not see the mode at z = 0.5", LQR_MODEL,
       {{"g1.json", ModelJson("[[0.9, 0.0], [0.0, 0.5]]", "[[1.0], [1.0]]", "[[1.0, 0.0]]")}}, 2,
       "not observable (PBH test): the observer cannot estimate this mode, --set ident.model_file"},
      // C = [1 0] on the mode at z = -1: on the unit circle, so the observer DARE of the dual has no
      // stabilizing solution (a numerical failure, exit 1; z = 1 is rejected earlier: no steady state).
      {"AGivenModelWithoutAStabilizingObserverDare", "gave a G_1 whose output does not see its mode at z = -1",
       LQR_MODEL, {{"g1.json", ModelJson("[[0.9, 0.0], [0.0, -1.0]]", "[[1.0], [1.0]]", "[[1.0, 0.0]]")}}, 1,
       "ident.model_file (observer: DARE of the dual of G_1: DesignObserver), no_stabilizing_solution"},
      {"AFigureNineCaseWithoutItsLeads", "gave [fig9] fewer m2 values than cases", RC " --set 'fig9.m2=[0]'", {}, 2,
       "fig9.m2"},
      {"AFigureNineCaseWhoseLeadsExceedAPeriod", "gave a Fig. 9 case m1 + m2 >= N (400 samples at 25 Hz)",
       RC " --set 'fig9.m1=[0,0,400]'", {}, 2, "m1 + m2 < N"},
      {"AnLqrConfigWithoutThePaperTargets", "left the paper's targets out of [surrogate.calibration] (no default)",
       "{bin}/spm-lqr run --config {dir}/lqr.toml --quiet",
       {{"lqr.toml", "[surrogate.calibration]\nenabled = true\n"}}, 2, "surrogate.calibration.target_settling_s, nan"},
      {"AnOfflineFitOfARowThatTableOneDoesNotHave", "named a Table I row that does not exist in [fitted_offline]",
       LQR " --set 'fitted_offline.parameter=\"surrogate.real_zero_hz\"' --set 'fitted_offline.rows=[\"clqr_simulation_1\"]'",
       {}, 2, "fitted_offline.rows, clqr_simulation_1"},
      {"AnOfflineFitThatNamesNoParameter", "listed offline-fitted rows without the parameter that was tuned",
       LQR " --set 'fitted_offline.rows=[\"clqr_sim_1\"]'", {}, 2, "fitted_offline.parameter"},
      {"AModelFromARunFolderThatLostAFile", "gave a results.json whose run folder misses a file it lists",
       LQR " --set ident.model_file={dir}/run/results.json --set ident.model_key=model_g1",
       {{"run/results.json", "{\"files\": [{\"name\": \"frf.csv\", \"bytes\": 4, \"sha256\": \"00\"}], \"model_g1\": {}}"}}, 2,
       "is missing"},
      // ---- the environment (exit 3): the output folder cannot take the run ----
      {"AnOutputFolderLockedByAnotherRun", "started a run into a folder another run holds (no --lock-wait-s)",
       "flock {dir}/out/.spm-lock " IDENT, {{"out/.spm-lock", ""}}, 3, "output folder locked by another run"},
      {"ARunStoppedBySigterm", "stopped a long run with SIGTERM (kill, a scheduler's time limit)",
       "timeout --preserve-status -s TERM 2 " RC, {}, 3, "stopped by a signal, the run, SIGTERM"},
      {"AFullDisk", "ran into a folder on a full disk", "sh {dir}/tiny_disk.sh " IDENT, {{"tiny_disk.sh", TINY_DISK_SH}}, 3,
       "No space left on device", true},
      {"AReadOnlyFolder", "ran into a folder on a read-only file system", "sh {dir}/read_only.sh " IDENT,
       {{"read_only.sh", READ_ONLY_SH}}, 3, "Read-only file system", true},
      // ---- spm-report ----
      {"ResultsOfAnUncommittedTreeToReport", "asked for reports of results made from uncommitted changes",
       "{bin}/spm-report --no-figures --results {dir}/results --studies {dir}/studies",
       {{"studies/s/report.toml", "[report]\ntitle = \"s\"\n"},
        {"results/s/results.json", "{\"stage\": \"x\", \"version\": {\"git\": \"abc-dirty\"}}"}},
       2, "uncommitted changes"},
      {"AMalformedReportSpec", "broke the TOML of a report.toml",
       "{bin}/spm-report --results {dir}/results --studies {dir}/studies",
       {{"studies/s/report.toml", "[[table\n"}}, 2, "malformed TOML"},
      {"AnUnknownStudyToReport", "asked spm-report for a study that has no report.toml",
       "{bin}/spm-report --results {dir}/results --studies {src}/studies --study nosuch", {}, 2, "no such study"},
      // ---- spm-rc on a given plant (issue 15) ----
      {"ARcDesignModelFileThatDoesNotExist", "named a plant.model_file that is not there",
       RC_GIVEN, {{"rc.toml", RC_GIVEN_TOML}}, 2, "plant.model_file"},
      {"ARcDesignModelFileThatIsNotJson", "gave a plant.model_file that is not JSON",
       RC_GIVEN, {{"rc.toml", RC_GIVEN_TOML}, {"g.json", "{\"a\": [[1"}}, 2, "plant.model_file"},
      {"ARcDesignModelKeyThatNamesNoModel", "named a model_key the results.json does not have",
       RC_GIVEN " --set plant.model_key=model_g9", {{"rc.toml", RC_GIVEN_TOML}, {"g.json", "{\"model_g1\": " RC_GIVEN_MODEL "}"}},
       2, "model_g9"},
      {"ARcDesignModelThatIsNotSiso", "gave a design model with two inputs",
       RC_GIVEN, {{"rc.toml", RC_GIVEN_TOML}, {"g.json", "{\"a\": [[0.5]], \"b\": [[1, 1]], \"c\": [[1]], \"d\": [[0, 0]], \"ts_s\": 1e-4}"}},
       2, "SISO model"},
      {"ARcDesignModelThatCannotBeConverted", "gave a model at 50 kHz with a real pole at z = -0.5 (no ZOH inverse)",
       RC_GIVEN, {{"rc.toml", RC_GIVEN_TOML}, {"g.json", "{\"a\": [[-0.5]], \"b\": [[1]], \"c\": [[1]], \"d\": [[0]], \"ts_s\": 2e-5}"}},
       2, "z <= 0"},
      {"ARcDesignModelBesideTheSurrogatePoleLists", "gave plant.model_file in a config that keeps the surrogate's [plant]",
       RC " --set plant.model_file={dir}/g.json", {{"g.json", RC_GIVEN_MODEL}}, 2, "not both"},
      {"ARcDesignModelWhosePidLoopIsUnstable", "gave a model the PID gains destabilise (Assumption 2)",
       RC_GIVEN " --set pid.kp=30.0", {{"rc.toml", RC_GIVEN_TOML}, {"g.json", RC_GIVEN_MODEL}}, 2, "Assumption 2"},
      {"ARcTruthModelWithAnInputDelay", "gave a discrete truth.model_file with an input delay (CVODE needs continuous)",
       RC_GIVEN " --set truth.model_file={dir}/t.json",
       {{"rc.toml", RC_GIVEN_TOML}, {"g.json", RC_GIVEN_MODEL},
        {"t.json", "{\"a\": [[0.9]], \"b\": [[0.1]], \"c\": [[1]], \"d\": [[0]], \"ts_s\": 1e-4, \"input_delay_samples\": 2}"}},
       2, "truth.model_file"},
      {"ARcMeasuredFrfFileThatDoesNotExist", "named a plant.frf_file that is not there",
       RC_GIVEN " --set plant.frf_file={dir}/none.csv", {{"rc.toml", RC_GIVEN_TOML}, {"g.json", RC_GIVEN_MODEL}}, 2,
       "plant.frf_file"},
      // ---- spm-rc as stages (issue 15 part 4: experiment; the design on the identified model) ----
      {"AnRcExperimentWithoutItsTable", "ran spm-rc experiment on a config without [experiment]",
       "{bin}/spm-rc experiment --config {dir}/rc.toml --quiet", {{"rc.toml", RC_SURROGATE_TOML}}, 2,
       "an [experiment] table for spm-rc experiment"},
      {"AnRcExperimentUpToNyquist", "asked spm-rc experiment for a sine at the 5 kHz Nyquist",
       RC_EXPERIMENT " --set experiment.freq_max_hz=5000.0", {}, 2,
       "below the Nyquist 1 / (2 plant.sample_time_s), --set experiment.freq_max_hz"},
      {"AnRcExperimentWithOnePoint", "asked spm-rc experiment for one excitation frequency",
       RC_EXPERIMENT " --set experiment.points=1", {}, 2, "experiment.points"},
      {"AnRcExperimentWithoutCoherence", "asked spm-rc experiment for one block per frequency (no coherence)",
       RC_EXPERIMENT " --set experiment.estimate.num_blocks=1", {}, 2,
       ">= 2 for spm-rc experiment (frf.csv carries the coherence of the blocks), --set experiment.estimate.num_blocks"},
      {"AnRcExperimentGivenADesignModel", "gave spm-rc experiment a plant.model_file (the design stage's input)",
       RC_EXPERIMENT " --set plant.model_file={dir}/g.json --set truth.surrogate=true", {{"g.json", RC_GIVEN_MODEL}}, 2,
       "empty for spm-rc experiment (it measures the surrogate of [plant]"},
      {"ARcTruthIntegratorOfAnUnknownName", "asked for a truth integrator that is neither cvode nor exact_zoh",
       RC " --set truth.integrator=rk4", {}, 2, "unknown value, expected cvode or exact_zoh, --set truth.integrator, rk4"},
      {"ARcTruthSurrogateBesideATruthFile", "asked for the surrogate as truth and gave a truth.model_file too",
       RC " --set truth.surrogate=true --set truth.model_file={dir}/t.json", {{"t.json", RC_GIVEN_MODEL}}, 2,
       "either truth.model_file or truth.surrogate, not both"},
      {"ARcTruthSurrogateWithoutTheSurrogate", "asked for the surrogate as truth in a config without its [plant] keys",
       RC_GIVEN " --set truth.surrogate=true", {{"rc.toml", RC_GIVEN_TOML}, {"g.json", RC_GIVEN_MODEL}}, 2,
       "the surrogate's [plant] keys written for truth.surrogate"},
      // ---- spm-preview with a model file (model.<axis>.model_file, issue 15) ----
      {"AZpkAndAModelFileForOneAxis", "gave [model.x] a model_file beside its ZPK",
       ANALYZE " --set model.x.model_file={dir}/g.json", {{"g.json", ModelJson("[[-1.0]]", "[[1.0]]", "[[1.0]]")}},
       2, "both a ZPK (gain, zeros, poles) and a model file given for one axis, --set model.x.model_file"},
      {"AMissingPreviewModelFile", "named a model.z.model_file that does not exist",
       ANALYZE " --set model.z.model_file={dir}/nope.json", {}, 2, "cannot read model file, --set model.z.model_file"},
      {"AMalformedPreviewModelFile", "gave spm-preview a model file cut off in the middle of a matrix",
       ANALYZE " --set model.z.model_file={dir}/g.json", {{"g.json", "{\"a\": [[-1.0]], \"b\": [[1.0]"}}, 2,
       "malformed JSON, --set model.z.model_file"},
      {"APreviewModelFileWithoutTheModelKey", "pointed model.z.model_file at a model object but kept model_key = model_g1",
       ANALYZE " --set model.z.model_file={dir}/g.json", {{"g.json", ModelJson("[[-1.0]]", "[[1.0]]", "[[1.0]]")}},
       2, "results file lacks the model, --set model.z.model_file"},
      {"ATwoInputPreviewModel", "gave spm-preview a model with two inputs",
       ANALYZE " --set model.z.model_file={dir}/g.json --set 'model.z.model_key=\"\"'",
       {{"g.json", ModelJson("[[-1.0]]", "[[1.0, 2.0]]", "[[1.0]]", "[[0.0, 0.0]]", "0")}}, 2,
       "SISO model, --set model.z.model_file"},
      {"AnUnstablePreviewModel", "gave spm-preview a continuous model with a pole at s = +1 rad/s",
       ANALYZE " --set model.z.model_file={dir}/g.json --set 'model.z.model_key=\"\"'",
       {{"g.json", ModelJson("[[1.0]]", "[[1.0]]", "[[1.0]]", "[[0.0]]", "0")}}, 2,
       "unstable plant: the bounded inverse and the preview analysis need a stable model, --set model.z.model_file"},
      {"AnUnstableDiscretePreviewModel", "gave spm-preview a discrete model with a pole at z = 1.5",
       ANALYZE " --set model.z.model_file={dir}/g.json --set 'model.z.model_key=\"\"'",
       {{"g.json", ModelJson("[[1.5]]", "[[1.0]]", "[[1.0]]", "[[0.0]]", "1e-06")}}, 2, "|z| = 1.5"},
      {"AModelKeyWithoutAModelFile", "set model.z.model_key but no model_file",
       ANALYZE " --set model.z.model_key=model_g1", {}, 2, "Violated constraint: a file name (required)"},
      {"ADiscretePreviewModelOffTheReferenceGridThatCannotBeConverted",
       "gave spm-preview a discrete model at 40 us with a real pole at z = -0.5 (no ZOH inverse) for a raster at 1 us",
       ANALYZE " --set model.z.model_file={dir}/g.json --set 'model.z.model_key=\"\"'",
       {{"g.json", ModelJson("[[-0.5]]", "[[1.0]]", "[[1.0]]", "[[0.0]]", "4e-05")}}, 2,
       "the discrete model cannot be converted to the reference's sample time (pole at z <= 0 on the real axis"},
      {"ADiscretePreviewModelWithAPoleAtZero", "gave spm-preview a discrete model with a pole at z = 0 (an FIR model)",
       ANALYZE " --set model.z.model_file={dir}/g.json --set 'model.z.model_key=\"\"'",
       {{"g.json", ModelJson("[[0.0]]", "[[1.0]]", "[[1.0]]", "[[1.0]]", "1e-06")}}, 2,
       "A is singular (a pole at z = 0): G^T(1/z) has no state-space form, --set model.z.model_file"},
      // ---- spm-image zscan (issue 15 part 7) ----
#define ZSCAN "{bin}/spm-image zscan --config {src}/studies/afm_z_grating/zscan.toml --quiet --set 'scan.line_rate_hz=[25.0]'"
#define ZSCAN_G ZSCAN " --set zscan.model_file={dir}/g.json --set 'zscan.model_key=\"\"' --set 'zscan.crop=[0,0,16,16]'" \
  " --set zscan.negate_plant=false"
#define ZSCAN_GOOD_G {"g.json", "{\"a\": [[0.5]], \"b\": [[0.5]], \"c\": [[1.0]], \"d\": [[0.0]], \"ts_s\": 4e-05}"}
      {"AZScanModelFileThatDoesNotExist", "gave spm-image zscan a model file that is not there",
       ZSCAN " --set zscan.model_file={dir}/nope.json", {}, 2, "cannot read model file"},
      {"AZScanModelFileThatIsMalformed", "gave spm-image zscan a model file cut off mid-way", ZSCAN_G,
       {{"g.json", "{\"a\": [[0.5]"}}, 2, "malformed JSON"},
      {"AZScanModelThatIsNotSiso", "gave spm-image zscan a model with two outputs", ZSCAN_G,
       {{"g.json", ModelJson("[[0.5]]", "[[1.0]]", "[[1.0], [2.0]]", "[[0.0], [0.0]]")}}, 2, "SISO model"},
      {"AControllerFileOfAnUnknownKind", "gave a controller file whose kind is none of the four of docs/CONTROLLERS.md",
       ZSCAN_G " --set zscan.controller_file={dir}/c.json", {ZSCAN_GOOD_G, {"c.json", "{\"kind\": \"fuzzy_logic\"}"}}, 2,
       "unknown controller kind"},
      {"AZScanImageWithTheWrongShape", "told spm-image zscan the image has 255 lines (it has 256)",
       ZSCAN_G " --set zscan.image_rows=255", {ZSCAN_GOOD_G}, 2, "more lines than image_rows"},
      {"AZScanImageWithANonIntegerPixel", "gave an image CSV with a fractional height",
       ZSCAN " --set zscan.model_file={dir}/g.json --set 'zscan.model_key=\"\"' --set zscan.image={dir}/img.csv"
       " --set zscan.image_rows=2 --set zscan.image_cols=3",
       {ZSCAN_GOOD_G, {"img.csv", "1,2,3\n4,5.5,6\n"}}, 2, "not a 16-bit integer count"},
      {"AZScanLineRateWhosePeriodIsNoWholeNumberOfSamples", "asked for 30 Hz lines at 25 kHz (833.3 samples per line)",
       ZSCAN_G " --set 'scan.line_rate_hz=[30.0]'", {ZSCAN_GOOD_G}, 2, "line period not a whole number of samples"},
      // ---- spm-lqr as stages (issue 15 part 4: experiment, design) ----
      {"ADesignWithoutAnIdentifiedModel", "ran spm-lqr design without ident.model_file",
       "{bin}/spm-lqr design --config {src}/studies/afm_clqr/lqr.toml --quiet", {}, 2,
       "a model file for spm-lqr design"},
      {"ADesignWithAMissingTruthModelFile", "named a truth.model_file that does not exist",
       "{bin}/spm-lqr design --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.model_file={dir}/g1.json "
       "--set 'ident.model_key=\"\"' --set truth.model_file={dir}/nope.json",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")}}, 2, "cannot read model file, --set truth.model_file"},
      {"ADesignWithAMalformedTruthModelFile", "gave a truth model file cut off in the middle of a matrix",
       "{bin}/spm-lqr design --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.model_file={dir}/g1.json "
       "--set 'ident.model_key=\"\"' --set truth.model_file={dir}/truth.json --set 'truth.model_key=\"\"'",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")}, {"truth.json", "{\"a\": [[0.9]], \"b\": "}}, 2,
       "malformed JSON, --set truth.model_file"},
      {"ADesignWithATruthResultsFileWithoutTheKey", "pointed truth.model_file at a bare model but kept truth.model_key",
       "{bin}/spm-lqr design --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.model_file={dir}/g1.json "
       "--set 'ident.model_key=\"\"' --set truth.model_file={dir}/g1.json",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")}}, 2, "results file lacks the model, --set truth.model_file"},
      {"ADesignWithATruthAtAnotherSampleTime", "gave a truth sampled at 1 kHz to the 25 kHz design",
       "{bin}/spm-lqr design --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.model_file={dir}/g1.json "
       "--set 'ident.model_key=\"\"' --set truth.model_file={dir}/truth.json --set 'truth.model_key=\"\"'",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")},
        {"truth.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]", "[[0.0]]", "0.001")}},
       2, "surrogate.sample_time_s = 4e-05 s, --set truth.model_file"},
      {"ADesignWithAContinuousTruthWithFeedthrough", "gave a continuous truth with D = 0.5 (the loop samples y "
       "before it applies u)",
       "{bin}/spm-lqr design --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.model_file={dir}/g1.json "
       "--set 'ident.model_key=\"\"' --set truth.model_file={dir}/truth.json --set 'truth.model_key=\"\"'",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")},
        {"truth.json", ModelJson("[[-100.0]]", "[[100.0]]", "[[1.0]]", "[[0.5]]", "0")}},
       2, "D = 0 for a continuous truth (the loop samples y before u), --set truth.model_file"},
      {"AnExperimentGivenAModel", "gave spm-lqr experiment a G_1 (the design stage's input)",
       "{bin}/spm-lqr experiment --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.model_file={dir}/g1.json",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")}}, 2, "design's input), --set ident.model_file"},
      {"AnExperimentWithoutCoherence", "asked spm-lqr experiment for one block per frequency (no coherence for frf.csv)",
       "{bin}/spm-lqr experiment --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.num_blocks=1", {}, 2,
       ">= 2 for spm-lqr experiment (frf.csv carries the coherence of the blocks), --set ident.num_blocks"},
      {"ATruthKeyGivenToRun", "gave spm-lqr run a [truth] key (only spm-lqr design has that section)",
       LQR " --set truth.model_file=truth.json", {}, 2, "unknown key, --set truth.model_file"},
      {"ADesignOnAnExperimentRunWithoutItsSurrogate", "gave as truth an experiment results.json whose surrogate was cut out",
       "{bin}/spm-lqr design --config {src}/studies/afm_clqr/lqr.toml --quiet --set ident.model_file={dir}/g1.json "
       "--set 'ident.model_key=\"\"' --set truth.model_file={dir}/experiment/results.json",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")},
        {"experiment/results.json", "{\"stage\": \"spm-lqr experiment\", \"truth_model\": " +
                                        ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]") + "}"}},
       2, "the surrogate object of a spm-lqr experiment run (table, targets, calibration.solver), --set truth.model_file"},
      // ---- spm-preview: the exported preview inverse (issue 15 part 6) ----
      {"AnExportedPreviewShorterThanTheModelsDelay", "asked spm-preview to export an inverse with 2 samples of preview "
       "for a model delayed by 3",
       ANALYZE " --set model.z.model_file={dir}/g.json --set 'model.z.model_key=\"\"' --set export.tp_samples=2",
       {{"g.json", "{\"a\": [[0.5]], \"b\": [[1.0]], \"c\": [[1.0]], \"d\": [[0.0]], \"ts_s\": 1e-06, "
                   "\"input_delay_samples\": 3}"}},
       2, "a preview of at least the input delay of axis z (n_d = 3 samples), --set export.tp_samples"},
      {"AnExportPreviewBelowMinusOne", "set spm-preview's export.tp_samples to -2 (-1 is the rule, else samples >= 0)",
       ANALYZE " --set model.z.model_file={dir}/g.json --set 'model.z.model_key=\"\"' --set export.tp_samples=-2",
       {{"g.json", ModelJson("[[0.5]]", "[[1.0]]", "[[1.0]]", "[[0.0]]", "1e-06")}}, 2,
       "tp_samples >= -1 (-1 = the rule), --set export.tp_samples"},
      {"AMeasuredFrfGivenToARunThatMeasuresItsOwn", "gave spm-lqr run a measured FRF for the margins while it identifies G_1 itself",
       LQR " --set ident.frf_file=frf.csv", {}, 2, "(spm-lqr run measures the FRF it identifies from), --set ident.frf_file"},
      {"AMissingMeasuredFrfForTheMargins", "named a measured FRF file that does not exist",
       LQR_MODEL " --set ident.frf_file={dir}/missing.csv", {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")}},
       2, "cannot open FRF file, --set ident.frf_file"},
      {"AMeasuredFrfWithNoPointsBelowNyquist", "gave a measured FRF whose points all lie above the design's Nyquist (12.5 kHz)",
       LQR_MODEL " --set ident.frf_file={dir}/frf.csv",
       {{"g1.json", ModelJson("[[0.9]]", "[[1.0]]", "[[1.0]]")}, {"frf.csv", "freq_hz,re,im\n20000,1,0\n30000,1,0\n"}},
       2, "at least 2 FRF points in (0, 12500 Hz] (Nyquist), --set ident.frf_file"},
      {"AMarginGridStartingAboveNyquist", "started the margins' grid above the design's Nyquist",
       LQR " --set margins.min_hz=20000", {}, 2, "below the Nyquist 12500 Hz of surrogate.sample_time_s, --set margins.min_hz"},
      // ---- spm-rc pid.design (issue 15 part 3) ----
      {"ARcOutputSignThatIsNotPlusOrMinusOne", "gave plant.output_sign = 2 (only +1 or -1 negate or keep the output)",
       RC_GIVEN " --set plant.output_sign=2", {{"rc.toml", RC_GIVEN_TOML}, {"g.json", RC_GIVEN_MODEL}}, 2,
       "output_sign 1 or -1, --set plant.output_sign"},
      {"ARcPhaseMarginTargetOutOfRange", "asked pid.design = phase_margin for a 95 deg target (a PID loop gives < 90)",
       RC_GIVEN " --set pid.design=phase_margin --set pid.target_phase_margin_deg=95.0",
       {{"rc.toml", RC_GIVEN_TOML}, {"g.json", RC_GIVEN_MODEL}}, 2, "--set pid.target_phase_margin_deg"},
      // ---- spm-image zscan methods feedback+preview and feedback+rc (issue 15 part 7) ----
      {"AZScanMethodThatDoesNotExist", "asked spm-image zscan for a method it does not have",
       ZSCAN_G " --set 'scan.methods=[\"feedback+magic\"]'", {ZSCAN_GOOD_G}, 2,
       "one of feedback, feedback+preview or feedback+rc"},
      {"AZScanRcLeadsLongerThanTheLine", "gave feedback+rc leads m1 + m2 beyond the 500 samples of a 50 Hz line",
       ZSCAN_G " --set 'scan.line_rate_hz=[50.0]' --set zscan.rc.m1=400 --set zscan.rc.m2=200", {ZSCAN_GOOD_G}, 2,
       "m1 + m2 < N"},
      {"AZScanPreviewShorterThanTheModelsDelay", "gave feedback+preview 1 sample of preview on a model with 3 of delay",
       ZSCAN_G " --set zscan.preview.preview_samples=1",
       {{"g.json", "{\"a\": [[0.5]], \"b\": [[0.5]], \"c\": [[1.0]], \"d\": [[0.0]], \"ts_s\": 4e-05, "
                   "\"input_delay_samples\": 3}"}}, 2,
       "preview_samples >= the model's input delay (3 samples), --set zscan.preview.preview_samples"},
  };
  return rows;
}

std::string Substitute(std::string s, const fs::path& dir) {
  const std::pair<std::string, std::string> keys[] = {
      {"{bin}", SPM_BIN_DIR}, {"{src}", SPM_SOURCE_DIR}, {"{data}", SPM_DATA_DIR}, {"{dir}", dir.string()}};
  for (const auto& [key, value] : keys) {
    for (size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + value.size())) {
      s.replace(at, key.size(), value);
    }
  }
  return s;
}

// gtest prints a failing row by its name and what the user did (not as bytes).
void PrintTo(const BadInput& row, std::ostream* os) { *os << row.name << " (" << row.user_error << ")"; }

class BadInputCatalogue : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputCatalogue, ExitsWithOneConventionLineAndWritesNothing) {
  const BadInput& row = GetParam();
  if (row.needs_mount && std::system("unshare -m --propagation private true >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "mounting inside unshare -m is not allowed here";
  }
  const auto dir = FreshTempDir("bad_" + row.name);
  for (const auto& f : row.fixtures) {
    fs::create_directories((dir / f.path).parent_path());
    std::ofstream(dir / f.path, std::ios::binary) << f.text;
  }
  const fs::path out = dir / "out";
  const size_t bin = row.command.find("{bin}/") + 6;  // the stage, after a wrapper such as flock
  const std::string stage = row.command.substr(bin, row.command.find(' ', bin) - bin);
  const auto r = RunCommand(Substitute(row.command, dir) + " --out " + out.string(), dir);
  SCOPED_TRACE(row.user_error);
  ExpectStageError(r, stage, row.exit_code, row.needle, out);
  fs::remove_all(dir);
}

TEST(BadInputCatalogueSize, HasAtLeastFortyRowsWithUniqueNames) {
  std::set<std::string> names;
  for (const auto& row : Catalogue()) names.insert(row.name);
  EXPECT_EQ(names.size(), Catalogue().size());
  EXPECT_GE(Catalogue().size(), 40u);
}

INSTANTIATE_TEST_SUITE_P(Rows, BadInputCatalogue, ::testing::ValuesIn(Catalogue()),
                         [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

}  // namespace
}  // namespace spm::test
