/// @brief Checkpoints and --resume: a resumed run is bit-identical to an uninterrupted one at one
/// thread; damaged checkpoints and changed scenes are refused with a message; frame ranges and
/// the frame offset number the files as the animation does.
#include "fabsim/core/Error.h"
#include "fabsim/scene/Checkpoint.h"
#include "fabsim/scene/Runner.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <fstream>
#include <map>
#include <sstream>

#include <fcntl.h>
#include <linux/fs.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "TestFiles.h"

using namespace fabsim;
namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& name) { return testfiles::absentDir("test_ckpt_" + name); }

std::string readBytes(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// stats.jsonl without the timings (the only fields that differ between identical runs).
std::vector<std::string> statsWithoutTimes(const fs::path& dir)
{
    std::vector<std::string> rows;
    std::ifstream in(dir / "stats.jsonl");
    std::string line;
    while (std::getline(in, line)) {
        nlohmann::json row = nlohmann::json::parse(line);
        row.erase("wall_seconds");
        row.erase("stage_seconds");
        rows.push_back(row.dump());
    }
    return rows;
}

/// An example at `cells` along its longest axis, writing PLY particles and OBJ surfaces (whose
/// bytes are a function of the state; VDB files carry a random UUID), no VDBs or previews.
nlohmann::json coarseJson(const std::string& example, int cells, int checkpointEvery)
{
    std::ifstream in(fs::path(FABSIM_SOURCE_DIR) / "examples" / example);
    nlohmann::json j = nlohmann::json::parse(in);
    j["domain"].erase("voxel_size");
    j["domain"]["resolution"] = cells;
    j["output"] = {{"particles", {{"vdb", false}, {"ply", true}}},
                   {"surface", {{"vdb", false}, {"obj", true}}},
                   {"fabs", {{"vdb", false}}},
                   {"preview", {{"enabled", false}}},
                   {"checkpoint_every", checkpointEvery}};
    if (!j.contains("probes")) j["probes"] = {{{"name", "mid"}, {"position", {1.0, 0.5, 0.1}}}};
    return j;
}

scene::Scene parse(const nlohmann::json& j) { return scene::parseScene(j, fs::path(FABSIM_SOURCE_DIR) / "examples"); }

std::string frameFile(const char* folder, int frame, const char* ext)
{
    char name[64];
    std::snprintf(name, sizeof name, "%s/%s.%04d.%s", folder, folder, frame, ext);
    return name;
}

/// Every written frame file and log of two output folders is byte for byte the same.
void expectSameOutputs(const fs::path& a, const fs::path& b, int firstFrame, int lastFrame)
{
    EXPECT_EQ(statsWithoutTimes(a), statsWithoutTimes(b));
    EXPECT_EQ(readBytes(a / "probes.csv"), readBytes(b / "probes.csv"));
    for (int f = firstFrame; f <= lastFrame; ++f) {
        for (const std::string& file : {frameFile("particles", f, "ply"), frameFile("surface", f, "obj")}) {
            ASSERT_TRUE(fs::exists(a / file)) << file;
            ASSERT_TRUE(fs::exists(b / file)) << file;
            EXPECT_TRUE(readBytes(a / file) == readBytes(b / file)) << file << " differs";
        }
    }
    EXPECT_FALSE(fs::exists(b / frameFile("particles", lastFrame + 1, "ply")));
}

scene::RunSummary run(const scene::Scene& s, const fs::path& dir, int frames, bool resume = false,
                      const std::function<void(const scene::Progress&)>& onProgress = {},
                      const std::atomic<bool>* abort = nullptr)
{
    scene::RunOptions options;
    options.outputDir = dir;
    options.frames = frames;
    options.resume = resume;
    options.onProgress = onProgress;
    options.abortRequested = abort;
    return scene::runScene(s, options);
}

std::string inputError(const std::function<void()>& f)
{
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(Checkpoint, AResumedRunIsBitIdenticalToAnUninterruptedOne)
{
    // A run stopped during frame 6 (frame 5 complete, the last checkpoint at frame 4) and resumed
    // computes frames 5 to 7 again: particles, surfaces, stats and probes equal the uninterrupted
    // run's, for a free-surface scene (APIC, volume control) and a FAB scene (seeding, ids).
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    for (const char* example : {"dam_break.json", "fab_source_sink.json"}) {
        SCOPED_TRACE(example);
        const scene::Scene s = parse(coarseJson(example, 16, 2));
        const fs::path whole = freshDir("whole"), pieces = freshDir("pieces");
        run(s, whole, 7);
        std::atomic<bool> abort{false};
        const scene::RunSummary stopped =
            run(s, pieces, 7, false, [&](const scene::Progress& p) { abort = abort || p.frame == 6; }, &abort);
        ASSERT_EQ(stopped.status, "aborted");
        ASSERT_EQ(statsWithoutTimes(pieces).size(), 6u); // frames 0..5
        ASSERT_TRUE(fs::exists(scene::checkpointPath(pieces, 4)));
        ASSERT_FALSE(fs::exists(scene::checkpointPath(pieces, 6)));
        const scene::RunSummary resumed = run(s, pieces, 7, true);
        EXPECT_EQ(resumed.status, "complete");
        EXPECT_EQ(resumed.resumedFrom, 4);
        EXPECT_EQ(resumed.framesWritten, 7);
        expectSameOutputs(whole, pieces, 0, 7);
        // The newest two checkpoints are kept: frame 6 and the run's last, 7.
        const auto kept = scene::listCheckpoints(pieces);
        ASSERT_EQ(kept.size(), 2u);
        EXPECT_EQ(kept[0].first, 7);
        EXPECT_EQ(kept[1].first, 6);
    }
}

TEST(Checkpoint, ARunCanBeExtendedFromItsLastFrame)
{
    // The checkpoint at a run's last frame continues it: 3 frames, then --resume to 5.
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const scene::Scene s = parse(coarseJson("dam_break.json", 12, 10));
    const fs::path whole = freshDir("extend_whole"), pieces = freshDir("extend_pieces");
    run(s, whole, 5);
    run(s, pieces, 3);
    EXPECT_EQ(scene::listCheckpoints(pieces).front().first, 3);
    EXPECT_EQ(run(s, pieces, 5, true).resumedFrom, 3);
    expectSameOutputs(whole, pieces, 0, 5);
}

TEST(Checkpoint, ACheckpointReadsBackTheExactState)
{
    const scene::Scene s = parse(coarseJson("fab_source_sink.json", 12, 1));
    const fs::path dir = freshDir("exact");
    run(s, dir, 2);
    const scene::Checkpoint c = scene::readCheckpoint(scene::checkpointPath(dir, 2));
    EXPECT_EQ(c.frame, 2);
    EXPECT_EQ(c.outputFrame, 2);
    EXPECT_NEAR(c.state.time, 2.0 / 24.0, 1e-12);
    EXPECT_GT(c.state.step, 1u);
    // The CFL's speed memory holds the last substep's speed (the sources' liquid moves).
    EXPECT_GT(c.state.recentSpeeds[(c.state.step - 1) % kSpeedMemory], 0.0);
    EXPECT_EQ(c.sceneHash, scene::sceneHash(scene::checkpointScene(s)));
    EXPECT_TRUE(c.particles.hasAffine());
    EXPECT_GT(c.particles.size(), 0u);
    EXPECT_EQ(c.totals.stats, readBytes(dir / "stats.jsonl"));
    EXPECT_EQ(c.totals.probes, readBytes(dir / "probes.csv"));
    // The particles are those of frame 2's PLY (same count; the file holds them in float).
    const std::string ply = readBytes(dir / frameFile("particles", 2, "ply"));
    EXPECT_NE(ply.find("element vertex " + std::to_string(c.particles.size()) + "\n"), std::string::npos);
}

TEST(Checkpoint, ADamagedCheckpointIsAClearErrorAndAnEarlierOneIsUsed)
{
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const scene::Scene s = parse(coarseJson("dam_break.json", 12, 1));
    const fs::path dir = freshDir("damaged");
    run(s, dir, 3);
    const fs::path newest = scene::checkpointPath(dir, 3), previous = scene::checkpointPath(dir, 2);
    const std::string good = readBytes(newest);
    const auto writeBytes = [&](const fs::path& file, const std::string& bytes) {
        std::ofstream out(file, std::ios::binary | std::ios::trunc);
        out << bytes;
    };
    const auto readError = [&] { return inputError([&] { scene::readCheckpoint(newest); }); };

    writeBytes(newest, good.substr(0, good.size() / 2));
    EXPECT_NE(readError().find("is truncated (" + std::to_string(good.size() / 2) + " bytes, the header says " +
                               std::to_string(good.size()) + ")"),
              std::string::npos)
        << readError();
    writeBytes(newest, good.substr(0, 10));
    EXPECT_NE(readError().find("is truncated (10 bytes, less than its header)"), std::string::npos) << readError();
    std::string flipped = good;
    flipped[flipped.size() * 3 / 4] ^= 0x10;
    writeBytes(newest, flipped);
    EXPECT_NE(readError().find("is corrupted (its checksum does not match"), std::string::npos) << readError();
    writeBytes(newest, std::string(good.size(), 'x'));
    EXPECT_NE(readError().find("is not a fabsim checkpoint"), std::string::npos) << readError();
    std::string version = good;
    version[8] = 9;
    writeBytes(newest, version);
    EXPECT_NE(readError().find("has checkpoint format version 9; this fabsim reads version " + std::to_string(scene::kCheckpointVersion)), std::string::npos)
        << readError();

    // --resume skips the damaged newest checkpoint for the previous one, and says so.
    scene::RunOptions options;
    options.outputDir = dir;
    options.frames = 3;
    options.resume = true;
    std::vector<std::string> warnings;
    options.onWarning = [&](const std::string& w) { warnings.push_back(w); };
    EXPECT_EQ(scene::runScene(s, options).resumedFrom, 2);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("checkpoint.0003.fabck: has checkpoint format version 9"), std::string::npos) << warnings[0];
    // With every checkpoint damaged it refuses, naming each problem.
    writeBytes(scene::checkpointPath(dir, 3), "");
    writeBytes(scene::checkpointPath(dir, 2), "");
    const std::string e = inputError([&] { run(s, dir, 3, true); });
    EXPECT_NE(e.find("--resume: no checkpoint could be read: "), std::string::npos) << e;
    EXPECT_NE(e.find("checkpoint.0002.fabck: is truncated (0 bytes"), std::string::npos) << e;
}

TEST(Checkpoint, ResumeRefusesAChangedSceneAndSaysWhatDiffers)
{
    nlohmann::json j = coarseJson("dam_break.json", 12, 1);
    const fs::path dir = freshDir("changed");
    run(parse(j), dir, 2);
    j["solver"]["cfl"] = 0.8;
    j["time"]["frames"] = 100; // the frame count and checkpoint_every may change
    j["output"]["checkpoint_every"] = 5;
    const std::string e = inputError([&] { run(parse(j), dir, 4, true); });
    EXPECT_NE(e.find("--resume: the scene differs from the one"), std::string::npos) << e;
    EXPECT_NE(e.find("solver.cfl: 1.0 in the checkpoint, 0.8 now; resume with the scene as it was"), std::string::npos) << e;
    EXPECT_EQ(e.find("time.frames"), std::string::npos) << e;
    j["solver"].erase("cfl");
    EXPECT_EQ(run(parse(j), dir, 4, true).resumedFrom, 2);
}

TEST(Checkpoint, ACheckpointFromAnEarlierVersionSaysSo)
{
    // A checkpoint whose scene lacks a setting this version resolves (here `solver.flip_affine`,
    // as written before it existed): the resume names the setting and the way out, instead of
    // suggesting the resolved scene, which would gain the key again.
    nlohmann::json j = coarseJson("dam_break.json", 12, 1);
    j["solver"]["transfer"] = "flip";
    const scene::Scene s = parse(j);
    const fs::path dir = freshDir("earlier");
    run(s, dir, 2);
    const fs::path file = scene::checkpointPath(dir, 2);
    scene::Checkpoint c = scene::readCheckpoint(file);
    nlohmann::json older = c.scene;
    ASSERT_TRUE(older["solver"].contains("flip_affine"));
    older["solver"].erase("flip_affine");
    Simulation sim = scene::makeSimulation(s);
    sim.restore(c.state, c.particles);
    scene::writeCheckpointBytes(file, scene::encodeCheckpoint(sim, c.frame, c.outputFrame, older, c.totals));
    const std::string e = inputError([&] { run(s, dir, 4, true); });
    EXPECT_NE(e.find("was written by an earlier fabsim, whose scenes had no solver.flip_affine (true): settings this "
                     "version adds"), std::string::npos) << e;
    EXPECT_NE(e.find("finish the run with the fabsim that started it, or start again with --overwrite"), std::string::npos) << e;
}

TEST(Checkpoint, ResumeWithoutACheckpointOrARunIsAnError)
{
    const scene::Scene none = parse(coarseJson("dam_break.json", 12, 0));
    const fs::path dir = freshDir("none");
    EXPECT_NE(inputError([&] { run(none, dir, 1, true); }).find("--resume: " + dir.string() + " holds no run to resume"),
              std::string::npos);
    EXPECT_FALSE(fs::exists(dir));
    run(none, dir, 1);
    EXPECT_FALSE(fs::exists(dir / "checkpoint"));
    const std::string e = inputError([&] { run(none, dir, 2, true); });
    EXPECT_NE(e.find("holds no checkpoint (the scene's output.checkpoint_every is 0, so none are written); run again "
                     "without --resume, with --overwrite to start over"),
              std::string::npos)
        << e;
    scene::RunOptions both;
    both.outputDir = dir;
    both.resume = both.overwrite = true;
    EXPECT_NE(inputError([&] { scene::runScene(none, both); }).find("--resume: give --resume"), std::string::npos);
}

TEST(FrameRange, StartEndAndOffsetNumberTheFilesAsTheAnimationDoes)
{
    // output.frame_offset 1001: simulation frame 0 is file 1001. --start-frame 1003
    // --end-frame 1005 simulates from t = 0 and writes 1003..1005 only, equal to the frames of
    // a whole run.
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    nlohmann::json j = coarseJson("dam_break.json", 12, 0);
    j["output"]["frame_offset"] = 1001;
    const scene::Scene s = parse(j);
    const fs::path whole = freshDir("offset_whole"), piece = freshDir("offset_piece");
    run(s, whole, 4);
    EXPECT_TRUE(fs::exists(whole / frameFile("particles", 1001, "ply")));
    EXPECT_TRUE(fs::exists(whole / frameFile("particles", 1005, "ply")));
    scene::RunOptions options;
    options.outputDir = piece;
    options.startFrame = 1003;
    options.endFrame = 1005;
    const scene::RunSummary r = scene::runScene(s, options);
    EXPECT_EQ(r.lastFrame, 1005);
    EXPECT_EQ(r.framesWritten, 4);
    const std::vector<std::string> stats = statsWithoutTimes(piece);
    ASSERT_EQ(stats.size(), 3u);
    const std::vector<std::string> all = statsWithoutTimes(whole);
    ASSERT_EQ(all.size(), 5u);
    for (int f = 0; f < 3; ++f) {
        EXPECT_EQ(stats[size_t(f)], all[size_t(f + 2)]);
        EXPECT_EQ(nlohmann::json::parse(stats[size_t(f)])["frame"], 1003 + f);
        const std::string file = frameFile("particles", 1003 + f, "ply");
        EXPECT_TRUE(readBytes(whole / file) == readBytes(piece / file)) << file;
    }
    for (int f : {1001, 1002, 1006}) EXPECT_FALSE(fs::exists(piece / frameFile("particles", f, "ply"))) << f;
    std::string probes = readBytes(piece / "probes.csv");
    EXPECT_EQ(probes.find("\n1002,"), std::string::npos);
    EXPECT_NE(probes.find("\n1003,"), std::string::npos);
}

TEST(FrameRange, BadRangesNameTheFlagAndTheFix)
{
    nlohmann::json j = coarseJson("dam_break.json", 8, 0);
    j["output"]["frame_offset"] = 10;
    const scene::Scene s = parse(j);
    const fs::path dir = freshDir("bad_range");
    const auto error = [&](std::optional<int> start, std::optional<int> end, int frames) {
        scene::RunOptions options;
        options.outputDir = dir;
        options.startFrame = start;
        options.endFrame = end;
        options.frames = frames;
        return inputError([&] { scene::runScene(s, options); });
    };
    EXPECT_EQ(error(5, std::nullopt, -1),
              "--start-frame: 5 comes before the shot's first frame 10 (output.frame_offset); give --start-frame 10 or later");
    EXPECT_EQ(error(std::nullopt, 9, -1),
              "--end-frame: 9 comes before the shot's first frame 10 (output.frame_offset); give --end-frame 10 or later");
    EXPECT_EQ(error(14, 12, -1), "--start-frame: 14 is after the last frame, 12; give a start at or before it, or a later --end-frame");
    EXPECT_EQ(error(std::nullopt, 12, 3), "--end-frame: give --frames (how many frames) or --end-frame (the number of the last frame), not both");
    EXPECT_FALSE(fs::exists(dir)) << "a refused range created the output folder";
    j["output"]["frame_offset"] = -1;
    EXPECT_THROW(parse(j), InputError);
}

TEST(FrameRange, ResumeWithAStartFrameContinuesFromACheckpointBeforeIt)
{
    // Checkpoints of frames 4 and 6 kept; --resume --start-frame 6 --end-frame 8 takes the one
    // of frame 4, simulates frame 5 again without writing it, and writes 6 to 8 as a whole run.
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const scene::Scene s = parse(coarseJson("dam_break.json", 12, 2));
    const fs::path whole = freshDir("start_whole"), pieces = freshDir("start_pieces");
    run(s, whole, 8);
    run(s, pieces, 6);
    scene::RunOptions options;
    options.outputDir = pieces;
    options.resume = true;
    options.startFrame = 6;
    options.endFrame = 8;
    EXPECT_EQ(scene::runScene(s, options).resumedFrom, 4);
    for (int f = 6; f <= 8; ++f) {
        const std::string file = frameFile("particles", f, "ply");
        EXPECT_TRUE(readBytes(whole / file) == readBytes(pieces / file)) << file;
    }
    EXPECT_FALSE(fs::exists(pieces / frameFile("particles", 5, "ply"))) << "frame 5 was recomputed, not written";
    std::vector<std::string> expected = statsWithoutTimes(whole);
    expected.erase(expected.begin() + 5);
    EXPECT_EQ(statsWithoutTimes(pieces), expected);
    // No checkpoint before the start: refused, naming the checkpoints there.
    options.startFrame = 1;
    const std::string e = inputError([&] { scene::runScene(s, options); });
    EXPECT_NE(e.find("--start-frame: the checkpoints in"), std::string::npos) << e;
    EXPECT_NE(e.find("none before --start-frame 1"), std::string::npos) << e;
}

namespace {

/// Every file under `dir` with its bytes.
std::map<std::string, std::string> folderContents(const fs::path& dir)
{
    std::map<std::string, std::string> files;
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir))
        files[fs::relative(e.path(), dir).string()] = e.is_regular_file() ? readBytes(e.path()) : std::string("(folder)");
    return files;
}

/// Sets or clears the immutable attribute of `file` (chattr +i / -i); false where the file
/// system or the user's privileges do not allow it.
bool setImmutable(const fs::path& file, bool on)
{
    const int fd = ::open(file.c_str(), O_RDONLY);
    if (fd < 0) return false;
    int flags = 0;
    bool ok = ::ioctl(fd, FS_IOC_GETFLAGS, &flags) == 0;
    if (ok) {
        flags = on ? flags | FS_IMMUTABLE_FL : flags & ~FS_IMMUTABLE_FL;
        ok = ::ioctl(fd, FS_IOC_SETFLAGS, &flags) == 0;
    }
    ::close(fd);
    return ok;
}

} // namespace

TEST(Checkpoint, AResumeThatWouldDropLaterFramesIsRefusedAndChangesNothing)
{
    // A run of 8 frames resumed with --end-frame 6: the checkpoint of frame 4 is the one to
    // continue from, and frames 7 and 8 would be removed and not computed again (they were,
    // silently). Refused before anything changes.
    const scene::Scene s = parse(coarseJson("dam_break.json", 10, 2));
    const fs::path dir = freshDir("drop_later");
    run(s, dir, 8);
    const auto before = folderContents(dir);
    scene::RunOptions options;
    options.outputDir = dir;
    options.resume = true;
    options.endFrame = 6;
    const std::string e = inputError([&] { scene::runScene(s, options); });
    EXPECT_NE(e.find("--end-frame: " + dir.string() + " holds frames up to 8, past this run's last frame 6; resuming "
                     "would delete frames 7 to 8 without computing them again. Give --end-frame 8 or later"),
              std::string::npos)
        << e;
    EXPECT_TRUE(folderContents(dir) == before) << "the refused resume changed the folder";
    options.endFrame = 8; // the whole run: continued from its last checkpoint
    EXPECT_EQ(scene::runScene(s, options).status, "complete");
}

TEST(Checkpoint, AFileThatCannotBeRemovedLeavesTheEarlierRunWhole)
{
    // --overwrite and --resume remove an earlier run's files all or none: one that cannot be
    // removed (here immutable; a read-only folder for a user who is not root) leaves every file
    // in place, with the summary as it was. It deleted the files listed before it.
    const scene::Scene s = parse(coarseJson("dam_break.json", 10, 2));
    const fs::path dir = freshDir("cannot_remove");
    run(s, dir, 6);
    const fs::path stuck = dir / frameFile("surface", 5, "obj");
    // Immutable (root), or for a user who is not root a read-only folder around it.
    const bool immutable = setImmutable(stuck, true);
    const bool readOnly = !immutable && ::geteuid() != 0;
    if (readOnly) fs::permissions(stuck.parent_path(), fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write,
                                  fs::perm_options::remove);
    const auto unlock = [&] {
        if (immutable) setImmutable(stuck, false);
        if (readOnly) fs::permissions(stuck.parent_path(), fs::perms::owner_write, fs::perm_options::add);
    };
    if (!immutable && !readOnly) GTEST_SKIP() << "root without CAP_LINUX_IMMUTABLE (or a file system without it): no file it cannot remove";
    const auto before = folderContents(dir);
    std::string overwriteError, resumeError;
    scene::RunOptions options;
    options.outputDir = dir;
    options.overwrite = true;
    try {
        scene::runScene(s, options);
    } catch (const IoError& e) {
        overwriteError = e.what();
    }
    const auto afterOverwrite = folderContents(dir);
    options.overwrite = false;
    options.resume = true;
    options.startFrame = 5; // from the checkpoint of frame 4: frames 5 and 6 are removed first
    try {
        scene::runScene(s, options);
    } catch (const IoError& e) {
        resumeError = e.what();
    }
    const auto afterResume = folderContents(dir);
    unlock();
    // The file that cannot move is the stuck one (immutable), or the first of its read-only folder.
    EXPECT_NE(overwriteError.find(immutable ? "cannot remove " + stuck.string() + " (an earlier run's output, --overwrite): "
                                            : "(an earlier run's output, --overwrite): "),
              std::string::npos)
        << overwriteError;
    EXPECT_NE(overwriteError.find("nothing was removed"), std::string::npos) << overwriteError;
    EXPECT_NE(resumeError.find(immutable ? "cannot remove " + stuck.string() + " (a frame after the checkpoint"
                                         : "(a frame after the checkpoint"),
              std::string::npos)
        << resumeError;
    EXPECT_TRUE(afterOverwrite == before) << "the refused --overwrite changed the folder";
    EXPECT_TRUE(afterResume == before) << "the refused --resume changed the folder";
    options.resume = false;
    options.startFrame.reset();
    options.overwrite = true;
    EXPECT_EQ(scene::runScene(s, options).status, "complete");
    EXPECT_FALSE(fs::exists(dir / ".fabsim-removing"));
    EXPECT_FALSE(fs::exists(dir / "surface" / ".fabsim-removing"));
}
