// libFuzzer entry point for the scene reader (tests/fuzz/SceneFuzz.h): an input that is neither
// accepted nor refused with a message aborts, so libFuzzer keeps it as a crash. Run from a clang
// build (docs/testing.md):  fabsim_fuzz_scene -dict=tests/fuzz/scene.dict CORPUS examples
#include "SceneFuzz.h"

#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string text(reinterpret_cast<const char*>(data), size);
    // Relative paths (meshes/paddle.obj) resolve as in the examples folder, the seed corpus.
    const fabsim::fuzz::Verdict v = fabsim::fuzz::checkSceneText(text, FABSIM_SOURCE_DIR "/examples");
    if (v.outcome == fabsim::fuzz::Outcome::Defect) {
        std::fprintf(stderr, "scene fuzz defect: %s\n", v.message.c_str());
        std::abort();
    }
    return 0;
}
