/// @brief OBJ parsing with line-numbered errors; atomic OBJ writing.
#include "fabsim/io/MeshIo.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"

#include <charconv>
#include <fstream>
#include <sstream>

namespace fabsim::io {

namespace {

bool parseIndex(const std::string& token, long vertexCount, uint32_t& out)
{
    const std::string first = token.substr(0, token.find('/'));
    long v = 0;
    const auto [ptr, ec] = std::from_chars(first.data(), first.data() + first.size(), v);
    if (ec != std::errc() || ptr != first.data() + first.size() || v == 0) return false;
    if (v < 0) v = vertexCount + v + 1; // relative index
    if (v < 1 || v > vertexCount) return false;
    out = uint32_t(v - 1);
    return true;
}

} // namespace

TriangleMesh readObj(const std::filesystem::path& path)
{
    std::ifstream in(path);
    if (!in) throw InputError(path.string(), "cannot open the mesh file (check the path; relative paths are relative to the scene file)");
    TriangleMesh mesh;
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        std::istringstream s(line);
        std::string tag;
        if (!(s >> tag) || tag[0] == '#') continue;
        const std::string where = path.string() + ":" + std::to_string(lineNo);
        if (tag == "v") {
            Vec3d p;
            if (!(s >> p[0] >> p[1] >> p[2]) || !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
                throw InputError(where, "a vertex needs three finite numbers: 'v x y z'");
            mesh.vertices.push_back(p);
        } else if (tag == "f") {
            std::vector<uint32_t> poly;
            std::string tok;
            while (s >> tok) {
                uint32_t idx;
                if (!parseIndex(tok, long(mesh.vertices.size()), idx))
                    throw InputError(where, "face index '" + tok + "' does not name one of the " +
                                                std::to_string(mesh.vertices.size()) + " vertices defined so far");
                poly.push_back(idx);
            }
            if (poly.size() < 3) throw InputError(where, "a face needs at least 3 vertices");
            for (size_t n = 1; n + 1 < poly.size(); ++n) mesh.triangles.push_back({poly[0], poly[n], poly[n + 1]});
        }
    }
    if (mesh.triangles.empty())
        throw InputError(path.string(), "the mesh has no faces; export it as a closed triangle or polygon mesh");
    return mesh;
}

void writeObj(const std::filesystem::path& path, const std::vector<Vec3d>& vertices,
              const std::vector<std::array<uint32_t, 3>>& triangles, const std::vector<std::array<uint32_t, 4>>& quads)
{
    writeFileAtomically(path, [&](std::ostream& out) {
        out << "# fabsim liquid surface\n";
        char buf[96];
        for (const Vec3d& v : vertices) {
            const int n = std::snprintf(buf, sizeof buf, "v %.6g %.6g %.6g\n", v[0], v[1], v[2]);
            out.write(buf, n);
        }
        for (const auto& t : triangles) out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
        for (const auto& q : quads) out << "f " << q[0] + 1 << ' ' << q[1] + 1 << ' ' << q[2] + 1 << ' ' << q[3] + 1 << '\n';
    });
}

} // namespace fabsim::io
