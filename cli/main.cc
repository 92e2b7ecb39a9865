/// @brief fabsim command line: `fabsim run`, `fabsim validate`.
#include "Commands.h"

#include "fabsim/core/Error.h"

#include <CLI/CLI.hpp>

#include <cstdio>

int main(int argc, char** argv)
{
    CLI::App app{"fabsim: liquid simulation with fluxed animated boundaries (Stomakhin & Selle 2017)"};
    app.set_version_flag("--version", std::string("fabsim ") + FABSIM_VERSION);
    app.require_subcommand(1);
    fabsim::cli::RunArgs run;
    CLI::App* runCmd = app.add_subcommand("run", "Simulate a scene and write frames, previews and stats");
    runCmd->add_option("scene", run.scene, "Scene file (JSON, see docs/scene-format.md)")->required()->check(CLI::ExistingFile);
    runCmd->add_option("--out,-o", run.out, "Output folder (created if missing)")->required();
    runCmd->add_option("--frames,-f", run.frames, "Number of frames (default: the scene's time.frames)")->check(CLI::Range(0, 1000000));
    runCmd->add_option("--threads,-j", run.threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 1024));
    runCmd->add_flag("--quiet,-q", run.quiet, "No progress bar");
    const char* upAxisHelp = "Up axis of written and read files, overriding the scene's output.up_axis: "
                             "z (Blender, the default) or y (Houdini, Maya)";
    runCmd->add_option("--up-axis", run.upAxis, upAxisHelp)->check(CLI::IsMember({"z", "y"}));
    std::string validateScene, validateUpAxis;
    CLI::App* validateCmd = app.add_subcommand("validate", "Check a scene file and print it with all defaults filled in");
    validateCmd->add_option("scene", validateScene, "Scene file")->required()->check(CLI::ExistingFile);
    validateCmd->add_option("--up-axis", validateUpAxis, upAxisHelp)->check(CLI::IsMember({"z", "y"}));
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        if (*runCmd) return fabsim::cli::runCommand(run);
        if (*validateCmd) return fabsim::cli::validateCommand(validateScene, validateUpAxis);
    } catch (const fabsim::InputError& e) {
        std::fprintf(stderr, "fabsim: error: %s\n", e.what());
        return 2;
    } catch (const fabsim::IoError& e) {
        std::fprintf(stderr, "fabsim: I/O error: %s\n", e.what());
        return 3;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fabsim: internal error: %s\n(please report this with the scene file)\n", e.what());
        return 4;
    }
    return 0;
}
