/// @brief fabsim command line: `fabsim run`, `fabsim validate`, `fabsim ocean`, `fabsim preview`.
///
/// Exit codes: 0 done, 2 bad input (scene or command line), 3 I/O error, 4 internal error,
/// 130 interrupted (Ctrl-C).
#include "Commands.h"
#include "Flags.h"

#include "fabsim/core/Allocator.h"
#include "fabsim/core/Error.h"
#include "fabsim/scene/Runner.h"

#include <CLI/CLI.hpp>

#include <cstdio>

namespace {

/// Flags that `run` and `validate` share: the checks before any simulation.
void addCheckFlags(CLI::App* command, fabsim::cli::CheckArgs& check)
{
    command->add_option("--up-axis", check.upAxis,
                        "Up axis of written and read files, overriding the scene's output.up_axis: "
                        "z (Blender, the default) or y (Houdini, Maya)")
        ->check(fabsim::cli::upAxisName());
    command->add_option("--max-memory", check.maxMemory,
                        "Refuse scenes whose memory estimate exceeds this (e.g. 8G, 512M); "
                        "default: the memory available (MemAvailable)")
        ->check(fabsim::cli::memorySize());
    command->add_flag("--strict", check.strict, "Treat warnings (e.g. a scene that simulates nothing) as errors");
    command->add_option("--frame-offset", check.frameOffset,
                        "Number of the first frame (t = 0) in file names and stats, overriding the scene's "
                        "output.frame_offset (e.g. 1001)")
        ->check(fabsim::cli::wholeNumber(0, fabsim::scene::kMaxFrames, "--frame-offset 1001"));
}

} // namespace

int main(int argc, char** argv)
{
    using namespace fabsim::cli;
    fabsim::reuseFreedMemoryAcrossSteps(); // before any thread allocates (mesh and VDB solids load in parallel)
    CLI::App app{"fabsim: liquid simulation with fluxed animated boundaries (Stomakhin & Selle 2017)"};
    app.set_version_flag("--version", std::string("fabsim ") + FABSIM_VERSION);
    app.require_subcommand(1);
    RunArgs run;
    CLI::App* runCmd = app.add_subcommand("run", "Simulate a scene and write frames, previews and stats");
    runCmd->add_option("scene", run.scene, "Scene file (JSON, see docs/scene-format.md)")->required()->check(existingSceneFile());
    runCmd->add_option("--out,-o", run.out, "Output folder (created if missing; must be empty unless --overwrite or --resume)")
        ->required()
        ->check(outputFolder("--out out/dam_break"));
    runCmd->add_option("--frames,-f", run.frames, "Number of frames (default: the scene's time.frames)")
        ->check(wholeNumber(0, fabsim::scene::kMaxFrames, "--frames 24"));
    runCmd->add_option("--start-frame", run.startFrame,
                       "First frame to write (file numbering); earlier frames are simulated from t = 0, or from a "
                       "checkpoint with --resume, but not written")
        ->check(wholeNumber(0, fabsim::scene::kMaxFrameNumber, "--start-frame 1010"));
    runCmd->add_option("--end-frame", run.endFrame, "Last frame to simulate and write (file numbering; instead of --frames)")
        ->check(wholeNumber(0, fabsim::scene::kMaxFrameNumber, "--end-frame 1100"));
    runCmd->add_flag("--resume", run.resume,
                     "Continue the run in --out from its last checkpoint (output.checkpoint_every); the frames after "
                     "it are computed again");
    runCmd->add_option("--threads,-j", run.threads, "Worker threads (default: all cores)")
        ->check(wholeNumber(1, fabsim::scene::kMaxThreads, "--threads 2"));
    runCmd->add_flag("--quiet,-q", run.quiet, "No progress bar");
    runCmd->add_flag("--overwrite", run.overwrite,
                     "Replace the outputs of an earlier run in --out (other files in it are kept)");
    addCheckFlags(runCmd, run.check);
    ValidateArgs validate;
    CLI::App* validateCmd = app.add_subcommand("validate", "Check a scene file and print it with all defaults filled in");
    validateCmd->add_option("scene", validate.scene, "Scene file")->required()->check(existingSceneFile());
    addCheckFlags(validateCmd, validate.check);
    OceanArgs oceanArgs;
    CLI::App* oceanCmd = app.add_subcommand("ocean", "Write the procedural ocean surface of a scene per frame (OBJ + VDB level set)");
    oceanCmd->add_option("scene", oceanArgs.scene, "Scene file with \"oceans\"")->required()->check(existingSceneFile());
    oceanCmd->add_option("--out,-o", oceanArgs.out, "Output folder; frames go to OUT/ocean/")->required()->check(outputFolder("--out out/sea"));
    oceanCmd->add_option("--frames,-f", oceanArgs.frames, "Number of frames after frame 0 (default: the scene's time.frames)")
        ->check(wholeNumber(0, fabsim::scene::kMaxFrames, "--frames 24"));
    oceanCmd->add_option("--ocean", oceanArgs.ocean, "Which of the scene's oceans (default: the first)");
    oceanCmd->add_flag("--quiet,-q", oceanArgs.quiet, "No progress");
    oceanCmd->add_flag("--overwrite", oceanArgs.overwrite, "Replace the ocean frames of an earlier `fabsim ocean` in OUT/ocean/");
    addCheckFlags(oceanCmd, oceanArgs.check);
    PreviewArgs previewArgs;
    CLI::App* previewCmd =
        app.add_subcommand("preview", "Draw the previews of an output folder again from its written frames (another "
                                      "camera or size), without simulating; also while the run is writing it");
    previewCmd->add_option("folder", previewArgs.folder, "Output folder of `fabsim run` (OUT)")->required();
    previewCmd->add_option("--camera", previewArgs.camera,
                           "Camera position x,y,z (m, scene frame); looks at --target, or at the domain's centre")
        ->check(pointXyz("--camera 3,-2,1.5"));
    previewCmd->add_option("--target", previewArgs.target, "Point the camera looks at, x,y,z (m)")
        ->check(pointXyz("--target 1,0.5,0.2"));
    previewCmd->add_option("--fov", previewArgs.fov, "Vertical field of view in degrees (default: the scene's, 40)")
        ->check(numberBetween(0, 179, "--fov 35"));
    previewCmd->add_option("--width", previewArgs.width, "Image width in pixels (default: the scene's output.preview)")
        ->check(wholeNumber(16, 8192, "--width 1280"));
    previewCmd->add_option("--height", previewArgs.height, "Image height in pixels")->check(wholeNumber(16, 8192, "--height 720"));
    previewCmd->add_option("--frames,-f", previewArgs.frames,
                           "Frames FIRST-LAST (file numbers) or one frame (default: every complete frame)")
        ->check(frameRange());
    previewCmd->add_option("--start-frame", previewArgs.startFrame, "First frame (file number)")
        ->check(wholeNumber(0, fabsim::scene::kMaxFrameNumber, "--start-frame 1010"));
    previewCmd->add_option("--end-frame", previewArgs.endFrame, "Last frame (file number)")
        ->check(wholeNumber(0, fabsim::scene::kMaxFrameNumber, "--end-frame 1100"));
    previewCmd->add_option("--out-dir", previewArgs.outDir, "Folder for the PNGs (default: OUT/preview, replacing the run's)")
        ->check(outputFolder("--out-dir out/dam_break/look"));
    previewCmd->add_flag("--quiet,-q", previewArgs.quiet, "No progress");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e); // --help, --version
        std::fprintf(stderr, "fabsim: error: %s\n", describeParseError(e, app).c_str());
        return 2;
    }
    try {
        if (*runCmd) return runCommand(run);
        if (*validateCmd) return validateCommand(validate);
        if (*oceanCmd) return oceanCommand(oceanArgs);
        if (*previewCmd) return previewCommand(previewArgs);
    } catch (const fabsim::InputError& e) {
        std::fprintf(stderr, "fabsim: error: %s\n", e.what());
        return 2;
    } catch (const fabsim::IoError& e) {
        std::fprintf(stderr, "fabsim: I/O error: %s\n", e.what());
        return 3;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "fabsim: out of memory; use a coarser grid (domain.voxel_size or domain.resolution), or "
                             "free memory and re-run with --overwrite\n");
        return 4;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fabsim: internal error: %s\n(please report this with the scene file)\n", e.what());
        return 4;
    }
    return 0;
}
