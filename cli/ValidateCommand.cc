/// @brief `fabsim validate SCENE`: parse, report problems, print the resolved scene.
#include "Commands.h"

#include "fabsim/scene/Scene.h"

#include <cstdio>

namespace fabsim::cli {

int validateCommand(const std::string& path, const std::string& upAxis)
{
    scene::SceneOverrides overrides;
    if (!upAxis.empty()) overrides.upAxis = io::parseUpAxis(upAxis);
    const scene::Scene s = scene::loadSceneFile(path, overrides);
    for (const std::string& w : s.warnings) std::fprintf(stderr, "fabsim: warning: %s\n", w.c_str());
    const GridSpec& g = s.params.grid;
    std::fprintf(stderr, "%s: ok (%d x %d x %d cells, dx = %g m, %d frames at %g fps)\n", path.c_str(), g.resolution[0],
                 g.resolution[1], g.resolution[2], g.dx, s.frames, s.params.frameRate);
    std::printf("%s\n", s.resolved.dump(2).c_str());
    return 0;
}

} // namespace fabsim::cli
