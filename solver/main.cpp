// The sluice executable.
//
//   sluice run CASE.toml [--threads N] [--output DIR] [--quiet]
//                        [--restart CHECKPOINT] [--max-wall-time SECONDS]   run a case
//   sluice check CASE.toml                                        validate it and print the scene
//   sluice --version
//
// Everything is validated (case file parsed, particles seeded, fluid solver built, a restart's
// checkpoint read and matched to the case) before the output folder is created, so a bad case
// writes nothing. Exit status: 0 success, 1 usage error, 2 invalid case file (also a fluid grid
// the solver refuses, and a checkpoint that is unreadable, of another format version or written
// by another case), 3 the particles cannot be placed, 4 an I/O or run-time failure, 5 stopped
// early (SIGINT, SIGTERM or --max-wall-time) after the current step with a checkpoint written,
// 130 stopped at once by a second SIGINT. A usage error (an unknown command or option, a bad
// --threads, a missing case file) is one line, "sluice: error: ...", and exit status 1.
//
// Signals: the handlers only record the signal; the time loop polls it between steps. A second
// SIGINT while a stop is pending ends the process at once (_exit): files that were complete stay
// complete (the checkpoint and the XDMF indices are replaced by rename), the file being written
// at that instant may be cut short.
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <system_error>
#include <stdexcept>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include "solver/io/case_file.hpp"
#include "solver/io/checkpoint.hpp"
#include "solver/io/hdf5_snapshot.hpp"
#include "solver/particles/seeding.hpp"
#include "solver/restart.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"

namespace {

enum Exit : int { ok = 0, usage = 1, bad_case = 2, bad_seeding = 3, failure = 4, stopped = 5, interrupted = 130 };

/// The signal that asked the run to stop (0: none); the time loop polls it between steps.
volatile std::sig_atomic_t stop_signal = 0;

extern "C" void on_stop_signal(int sig) {
  if (sig == SIGINT && stop_signal != 0) _exit(interrupted);   // the second one: at once
  stop_signal = sig;
}

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// `--max-wall-time` text -> seconds (>= 0, finite), or the reason it is none.
std::optional<double> parse_seconds(const std::string& text, std::string& why) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !(v >= 0.0) || !std::isfinite(v)) {
    why = fmt::format("--max-wall-time expects a number of seconds >= 0, got '{}'", text);
    return std::nullopt;
  }
  return v;
}

/// Most threads `--threads` accepts: far above any machine sluice runs on, far below what would
/// exhaust the system creating them.
constexpr int max_threads = 1024;

/// A usage error: one short line, and where to look. Returns the usage exit status.
int usage_error(const std::string& what) {
  std::cerr << "sluice: error: " << what << "\n(see sluice --help, sluice run --help)\n";
  return usage;
}

/// `--threads` text -> a thread count, or the reason it is none.
std::optional<int> parse_threads(const std::string& text, std::string& why) {
  int n = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec != std::errc() || end != text.data() + text.size() || n < 1 || n > max_threads) {
    why = fmt::format("--threads expects a whole number from 1 to {}, got '{}'", max_threads, text);
    return std::nullopt;
  }
  return n;
}

/// The case file must be a readable file; the reason if not.
std::string case_file_problem(const std::string& file) {
  std::error_code ec;
  const auto st = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(st)) return fmt::format("no case file '{}' (no such file)", file);
  if (std::filesystem::is_directory(st)) return fmt::format("the case file '{}' is a directory", file);
  if (!std::ifstream(file)) return fmt::format("cannot read the case file '{}'", file);
  return {};
}

/// Parses and builds the scene; prints the problems and returns the exit code on failure.
int prepare(const std::string& file, sluice::CaseParams& params, sluice::Scene& scene) {
  try {
    params = sluice::read_case_file(file);
    scene = sluice::build_scene(params);
    return ok;
  } catch (const sluice::CaseFileError& e) {
    std::cerr << e.what() << '\n';
    return bad_case;
  } catch (const sluice::seeding::SeedingError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return bad_seeding;
  } catch (const std::invalid_argument& e) {
    // The fluid solver's own checks (e.g. every cell solid) behind the parser's.
    std::cerr << file << ": error: " << e.what() << '\n';
    return bad_case;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sluice: CFD-DEM solver for liquid-solid flows with hard-sphere collisions"};
  app.set_version_flag("--version", std::string("sluice ") + SLUICE_VERSION);
  app.require_subcommand(1);

  std::string case_file;
  std::string threads_text;
  std::string output_dir;
  bool quiet = false;
  std::string restart_file;
  std::string max_wall_text;
  CLI::App* run = app.add_subcommand("run", "run a case");
  run->add_option("case", case_file, "case file (TOML)")->required();
  run->add_option("--threads", threads_text, "OpenMP threads, 1 to 1024 (default: OMP_NUM_THREADS or all cores)")
      ->type_name("N");
  run->add_option("--output", output_dir, "output folder (default: run.output_dir of the case; with --restart, the checkpoint's folder)")
      ->type_name("DIR");
  run->add_flag("--quiet", quiet, "no progress line and no summary on stdout");
  run->add_option("--restart", restart_file, "continue from this checkpoint (a checkpoint.h5 of an earlier run of the case)")
      ->type_name("CHECKPOINT");
  run->add_option("--max-wall-time", max_wall_text,
                  "stop after the first step that ends this long after the start, with a checkpoint (exit status 5)")
      ->type_name("SECONDS");

  CLI::App* check = app.add_subcommand("check", "validate a case and print its scene");
  check->add_option("case", case_file, "case file (TOML)")->required();

  // A first word that is no command: CLI11 would only say that a command is required.
  if (argc > 1 && argv[1][0] != '-' && std::string_view(argv[1]) != "run" && std::string_view(argv[1]) != "check")
    return usage_error(fmt::format("unknown command '{}' (the commands are run and check)", argv[1]));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e) == 0 ? ok : usage;
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e) == 0 ? ok : usage;
  } catch (const CLI::ExtrasError&) {
    // Name the first argument that is not understood (CLI11 lists them in reverse).
    const CLI::App* sub = *run ? run : check;
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--threads" || a == "--output" || a == "--restart" || a == "--max-wall-time") {
        ++i;
        continue;
      }
      if (a.rfind("--threads=", 0) == 0 || a.rfind("--output=", 0) == 0 || a.rfind("--restart=", 0) == 0 ||
          a.rfind("--max-wall-time=", 0) == 0 || a == "--quiet" || a == "-h" || a == "--help")
        continue;
      if (a.rfind('-', 0) == 0) {
        const bool near_threads = a.rfind("--thread", 0) == 0 || a == "-t" || a == "-j";
        return usage_error(fmt::format("unknown option '{}' for sluice {}{}", a, sub->get_name(),
                                       near_threads ? " (did you mean --threads?)" : ""));
      }
      if (a != case_file) return usage_error(fmt::format("unexpected argument '{}': give one case file", a));
    }
    return usage_error("unexpected arguments");
  } catch (const CLI::ParseError& e) {
    if (argc == 1) return usage_error("no command: sluice run CASE.toml or sluice check CASE.toml");
    if (std::string_view(e.what()) == "case is required") return usage_error("no case file given");
    return usage_error(e.what());
  }
  std::optional<int> threads;
  if (!threads_text.empty() || run->count("--threads") > 0) {
    std::string why;
    threads = parse_threads(threads_text, why);
    if (!threads) return usage_error(why);
  }
  if (run->count("--output") > 0 && output_dir.empty()) return usage_error("--output expects a folder, got ''");
  std::optional<double> max_wall_time;
  if (run->count("--max-wall-time") > 0) {
    std::string why;
    max_wall_time = parse_seconds(max_wall_text, why);
    if (!max_wall_time) return usage_error(why);
  }
  if (run->count("--restart") > 0) {
    std::error_code ec;
    if (restart_file.empty()) return usage_error("--restart expects a checkpoint file, got ''");
    if (!std::filesystem::is_regular_file(restart_file, ec))
      return usage_error(fmt::format("no checkpoint file '{}' (no such file)", restart_file));
  }
  if (const std::string why = case_file_problem(case_file); !why.empty()) return usage_error(why);

  sluice::CaseParams params;
  sluice::Scene scene;
  if (const int rc = prepare(case_file, params, scene); rc != ok) return rc;

  if (*check) {
    std::cout << scene.describe();
    std::cout << "case file OK\n";
    return ok;
  }

  std::optional<sluice::StateArchive> restart;
  if (!restart_file.empty()) {
    try {
      restart = sluice::read_checkpoint(restart_file);
      sluice::check_restart(*restart, scene, restart_file, case_file);
    } catch (const sluice::CheckpointError& e) {
      std::cerr << e.what() << '\n';
      return bad_case;
    }
  }

  if (threads) omp_set_num_threads(*threads);
  sluice::RunOptions opt;
  // A restart continues in the checkpoint's folder unless told otherwise.
  std::filesystem::path restart_dir = std::filesystem::path(restart_file).parent_path();
  if (restart_dir.empty()) restart_dir = ".";
  opt.output_dir = !output_dir.empty() ? std::filesystem::path(output_dir)
                   : restart                ? restart_dir
                                            : std::filesystem::path(params.run.output_dir);
  opt.progress = quiet ? nullptr : &std::cout;
  opt.provenance = sluice::Provenance{case_file, std::vector<std::string>(argv, argv + argc)};
  opt.restart = restart ? &*restart : nullptr;
  if (restart) opt.restart_folder = restart_dir;
  opt.stop_flag = &stop_signal;
  opt.max_wall_time = max_wall_time;
  install_stop_handlers();
  if (restart && restart->u64.count("meta/threads") > 0 &&
      restart->count("meta/threads") != static_cast<std::uint64_t>(omp_get_max_threads()))
    std::cerr << fmt::format("sluice: warning: the checkpoint was written by a run on {} threads, this one has {}: only "
                             "the parts of a run that are thread-count independent continue bit for bit\n",
                             restart->count("meta/threads"), omp_get_max_threads());
  try {
    if (!quiet) std::cout << scene.describe() << fmt::format("output      {}\n", opt.output_dir->string());
    if (!quiet && restart)
      std::cout << fmt::format("restart     from {} at step {}, t = {} s\n", restart_file, restart->count("meta/step"),
                               restart->scalar("meta/time"));
    const sluice::RunSummary sum = sluice::run_scene(scene, opt);
    if (!quiet) std::cout << sum.text();
    if (!sum.stopped_early.empty()) {
      const std::filesystem::path ck = *opt.output_dir / sluice::checkpoint_file_name;
      std::cerr << fmt::format("sluice: stopped by {} after step {} (t = {} s); checkpoint written: {}\n"
                               "continue with: sluice run {} --restart {}\n",
                               sum.stopped_early, sum.steps, sum.t_end, ck.string(), case_file, ck.string());
      return stopped;
    }
  } catch (const sluice::CheckpointError& e) {
    // A checkpoint whose fingerprint matches but whose state does not (a damaged file).
    std::cerr << fmt::format("{}: error: not a complete checkpoint of this case: {}\n", restart_file, e.what());
    return bad_case;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return failure;
  }
  return ok;
}
