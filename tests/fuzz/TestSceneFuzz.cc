// The seeded mutation test of the scene reader (issue #10): every example, mutated, must be
// either accepted or refused with a message; never a crash, another exception or a hang.
// FABSIM_FUZZ_INPUTS sets the number of inputs (default 1500; the long runs in bench/RESULTS.md
// used more, under ASan+UBSan), FABSIM_FUZZ_SEED the seed.
#include "SceneFuzz.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace fabsim;

namespace {

uint64_t envNumber(const char* name, uint64_t fallback)
{
    const char* v = std::getenv(name);
    return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

std::string readText(const fs::path& p)
{
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

} // namespace

TEST(SceneFuzz, MutatedExamplesAreAcceptedOrRefusedWithAMessage)
{
    const uint64_t inputs = envNumber("FABSIM_FUZZ_INPUTS", 1500);
    const uint64_t seed = envNumber("FABSIM_FUZZ_SEED", 20261217);
    std::vector<fs::path> examples;
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(FABSIM_SOURCE_DIR) / "examples"))
        if (entry.path().extension() == ".json") examples.push_back(entry.path());
    std::sort(examples.begin(), examples.end());
    ASSERT_GE(examples.size(), 11u);

    size_t accepted = 0, refused = 0, refusedWithPath = 0, defects = 0;
    double slowest = 0;
    std::string slowestInput;
    for (size_t e = 0; e < examples.size(); ++e) {
        const fs::path& example = examples[e];
        // Unmutated, every example is accepted: the mutations start from valid scenes.
        ASSERT_EQ(fuzz::checkSceneText(readText(example), example.parent_path()).outcome, fuzz::Outcome::Accepted)
            << example;
        const fuzz::SceneMutator mutator(nlohmann::json::parse(readText(example)), seed + e);
        const uint64_t count = inputs / examples.size() + (e < inputs % examples.size() ? 1 : 0);
        for (uint64_t i = 0; i < count; ++i) {
            const std::string text = mutator.mutate(i);
            const auto start = std::chrono::steady_clock::now();
            const fuzz::Verdict v = fuzz::checkSceneText(text, example.parent_path());
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            if (seconds > slowest) {
                slowest = seconds;
                slowestInput = example.filename().string() + " #" + std::to_string(i);
            }
            switch (v.outcome) {
            case fuzz::Outcome::Accepted: ++accepted; break;
            case fuzz::Outcome::Refused:
                ++refused;
                // "path: message" (InputError's form), the path a JSON path or a file.
                refusedWithPath += v.message.find(": ") != std::string::npos;
                break;
            case fuzz::Outcome::Defect:
                ++defects;
                ADD_FAILURE() << example.filename() << " input " << i << " (seed " << seed + e << "): " << v.message
                              << "\n--- input ---\n" << text.substr(0, 4000);
                break;
            }
        }
    }
    const size_t total = accepted + refused + defects;
    std::printf("scene fuzz: %zu inputs from %zu examples, seed %llu: %zu accepted, %zu refused (%zu naming a path),"
                " %zu defects; slowest %.3f s (%s)\n",
                total, examples.size(), (unsigned long long)seed, accepted, refused, refusedWithPath, defects, slowest,
                slowestInput.c_str());
    EXPECT_EQ(defects, 0u);
    // Mutations that mostly leave a scene valid would test nothing: most inputs must be refused.
    EXPECT_GT(double(refused), 0.5 * double(total));
    // Every refusal names where it is (a JSON path or the file with line and column).
    EXPECT_EQ(refusedWithPath, refused);
    // A hang shows as a slow input long before the test's timeout: reading and checking a scene
    // samples at most ~2^20 points per shape (SceneCheck.h), well under a second here.
    EXPECT_LT(slowest, 5.0) << slowestInput;
}
