/// @brief `fabsim validate SCENE`: parse, report problems and the memory estimate, print the
/// resolved scene.
#include "Commands.h"

#include <cstdio>

namespace fabsim::cli {

int validateCommand(const ValidateArgs& args)
{
    const scene::Scene s = loadAndCheckScene(args.scene, args.check, -1, false);
    const GridSpec& g = s.params.grid;
    std::fprintf(stderr, "%s: ok (%d x %d x %d cells, dx = %g m, %d frames at %g fps)\n", args.scene.c_str(),
                 g.resolution[0], g.resolution[1], g.resolution[2], g.dx, s.frames, s.params.frameRate);
    std::printf("%s\n", s.resolved.dump(2).c_str());
    return 0;
}

} // namespace fabsim::cli
