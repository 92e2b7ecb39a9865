#include "SceneFuzz.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Random.h"
#include "fabsim/scene/Scene.h"
#include "fabsim/scene/SceneCheck.h"

#include <array>
#include <limits>
#include <vector>

namespace fabsim::fuzz {

Verdict checkSceneText(const std::string& text, const std::filesystem::path& baseDir, double memoryLimitBytes)
{
    try {
        const scene::Scene s = scene::loadSceneText(text, "fuzz.json", baseDir);
        const scene::SceneCheck c = scene::checkScene(s);
        scene::requireMemory(s, c.memory, memoryLimitBytes, "the fuzz limit");
        return {Outcome::Accepted, {}};
    } catch (const InputError& e) {
        const std::string what = e.what();
        return {what.empty() ? Outcome::Defect : Outcome::Refused, what};
    } catch (const std::exception& e) {
        return {Outcome::Defect, std::string("unexpected exception: ") + e.what()};
    } catch (...) {
        return {Outcome::Defect, "unexpected non-standard exception"};
    }
}

namespace {

using nlohmann::json;

/// A stream of random numbers from (seed, index): SplitMix64 on a counter.
class Rng {
public:
    Rng(uint64_t seed, uint64_t index) : mState(hashMix(hashMix(seed) ^ index)) {}
    uint64_t next() { return hashMix(mState++); }
    size_t below(size_t n) { return size_t(next() % n); }
    bool chance(double p) { return double(next() >> 11) * (1.0 / 9007199254740992.0) < p; }

private:
    uint64_t mState;
};

/// Values that break readers: wrong types, extremes, empties, paths that are not files.
json hostileValue(Rng& rng)
{
    const double inf = std::numeric_limits<double>::max();
    switch (rng.below(24)) {
    case 0: return nullptr;
    case 1: return true;
    case 2: return 0;
    case 3: return -1;
    case 4: return inf;
    case 5: return -inf;
    case 6: return std::numeric_limits<double>::denorm_min();
    case 7: return int64_t(1) << 31;
    case 8: return std::numeric_limits<int64_t>::min();
    case 9: return std::numeric_limits<uint64_t>::max();
    case 10: return 1e20;
    case 11: return 0.5;
    case 12: return "";
    case 13: return "x";
    case 14: return std::string(2000, 'a');
    case 15: return "../../../../../../etc/passwd";
    case 16: return "/";
    case 17: return json::array();
    case 18: return json::object();
    case 19: return json::array({0, 0, 0});
    case 20: return json::array({inf, inf, inf});
    case 21: return json::array({-1, -1, -1});
    case 22: return json::array({1, 2});
    default: {
        json deep = json::array();
        for (size_t d = 0, depth = 1 + rng.below(3000); d < depth; ++d) deep = json::array({deep});
        return deep;
    }
    }
}

void collectPointers(const json& node, const json::json_pointer& at, std::vector<json::json_pointer>& out)
{
    out.push_back(at);
    if (node.is_object()) {
        for (auto it = node.begin(); it != node.end(); ++it) collectPointers(it.value(), at / it.key(), out);
    } else if (node.is_array()) {
        for (size_t i = 0; i < node.size(); ++i) collectPointers(node[i], at / i, out);
    }
}

std::string misspell(std::string key, Rng& rng)
{
    if (key.empty() || rng.chance(0.3)) return key + "_";
    const size_t i = rng.below(key.size());
    if (rng.chance(0.5)) key.erase(i, 1);
    else key[i] = char('a' + rng.below(26));
    return key;
}

/// One structure-aware mutation at a random node of `scene`.
void mutateOnce(json& scene, Rng& rng)
{
    std::vector<json::json_pointer> nodes;
    collectPointers(scene, json::json_pointer(), nodes);
    const json::json_pointer at = nodes[rng.below(nodes.size())];
    json& node = scene[at];
    const bool isRoot = at.empty();
    switch (rng.below(8)) {
    case 0: node = hostileValue(rng); break;
    case 1: { // scale or shift a number
        if (!node.is_number()) { node = hostileValue(rng); break; }
        static constexpr std::array<double, 8> kFactors{0.0, -1.0, 1e6, 1e-6, 10.0, 0.1, 1e300, -1e-300};
        node = node.get<double>() * kFactors[rng.below(kFactors.size())] + (rng.chance(0.2) ? 1.0 : 0.0);
        break;
    }
    case 2: // drop the node
        if (isRoot) { node = json::object(); break; }
        if (json& parent = scene[at.parent_pointer()]; parent.is_object()) parent.erase(at.back());
        else parent.erase(std::stoul(at.back()));
        break;
    case 3: { // misspell a key
        if (isRoot || !scene[at.parent_pointer()].is_object()) { node = hostileValue(rng); break; }
        json& parent = scene[at.parent_pointer()];
        json value = std::move(node);
        parent.erase(at.back());
        parent[misspell(at.back(), rng)] = std::move(value);
        break;
    }
    case 4: // another node's value here (a shape where a vector goes, a FAB where a probe goes)
        node = json(scene[nodes[rng.below(nodes.size())]]);
        break;
    case 5: // an array emptied, or grown by copies of an element
        if (!node.is_array() || node.empty()) { node = json::array(); break; }
        if (rng.chance(0.3)) node = json::array();
        else for (size_t n = 1 + rng.below(3); n > 0; --n) node.push_back(json(node[rng.below(node.size())]));
        break;
    case 6: // an unknown key
        if (node.is_object()) node["unknown_" + std::to_string(rng.below(100))] = hostileValue(rng);
        else node = json::object({{"type", hostileValue(rng)}});
        break;
    default: // a string made hostile, anything else retyped
        node = node.is_string() ? json(misspell(node.get<std::string>(), rng)) : hostileValue(rng);
        break;
    }
}

/// Byte-level damage to serialised text: what a truncated copy or a stray edit leaves.
void damageBytes(std::string& text, Rng& rng)
{
    if (text.empty()) return;
    switch (rng.below(4)) {
    case 0: text.resize(rng.below(text.size())); break;
    case 1: text[rng.below(text.size())] = char(rng.next()); break;
    case 2: text.insert(rng.below(text.size()), std::string(1 + rng.below(8), char(rng.next()))); break;
    default: {
        const size_t from = rng.below(text.size());
        text.erase(from, 1 + rng.below(64));
        break;
    }
    }
}

} // namespace

SceneMutator::SceneMutator(nlohmann::json scene, uint64_t seed) : mScene(std::move(scene)), mSeed(seed) {}

std::string SceneMutator::mutate(uint64_t index) const
{
    Rng rng(mSeed, index);
    json scene = mScene;
    for (size_t n = 1 + rng.below(3); n > 0; --n) mutateOnce(scene, rng);
    std::string text = scene.dump(rng.chance(0.5) ? 2 : -1);
    if (rng.chance(0.2)) damageBytes(text, rng);
    return text;
}

} // namespace fabsim::fuzz
