/// @brief OBJ parsing with line-numbered errors; atomic OBJ writing.
#include "fabsim/io/MeshIo.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <tuple>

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

TriangleMesh readObj(const std::filesystem::path& path, UpAxis up)
{
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw InputError(path.string(), "is a folder, not an OBJ mesh file; give the mesh's .obj file");
    std::string extension = path.extension().string();
    for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (extension == ".vdb")
        throw InputError(path.string(), "is a VDB file, and a mesh shape reads OBJ; for a VDB level set give "
                                        "{\"type\": \"level_set\", \"file\": ...} instead");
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
            mesh.vertices.push_back(fromFile(up, p));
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

MeshEdges meshEdges(const TriangleMesh& mesh)
{
    // Weld by position: each vertex maps to the first vertex with the same coordinates.
    std::vector<uint32_t> order(mesh.vertices.size()), weld(mesh.vertices.size());
    for (uint32_t v = 0; v < order.size(); ++v) order[v] = v;
    const auto less = [&](uint32_t a, uint32_t b) {
        const Vec3d& p = mesh.vertices[a];
        const Vec3d& q = mesh.vertices[b];
        return std::tie(p[0], p[1], p[2], a) < std::tie(q[0], q[1], q[2], b);
    };
    std::sort(order.begin(), order.end(), less);
    for (size_t n = 0; n < order.size(); ++n)
        weld[order[n]] = n > 0 && mesh.vertices[order[n]] == mesh.vertices[order[n - 1]] ? weld[order[n - 1]] : order[n];
    // Each triangle's three edges as (smaller, larger) welded vertex pairs, counted after a sort.
    struct Edge {
        uint64_t key;
        uint32_t a, b; ///< the vertices as read, for the message
    };
    std::vector<Edge> edges;
    edges.reserve(3 * mesh.triangles.size());
    for (const auto& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) {
            const uint32_t a = t[size_t(e)], b = t[size_t((e + 1) % 3)];
            uint64_t u = weld[a], w = weld[b];
            if (u == w) continue; // a degenerate triangle's collapsed edge
            if (u > w) std::swap(u, w);
            edges.push_back({(u << 32) | w, a, b});
        }
    std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.key < y.key; });
    MeshEdges out;
    for (size_t n = 0; n < edges.size();) {
        size_t m = n + 1;
        while (m < edges.size() && edges[m].key == edges[n].key) ++m;
        if (m - n == 1) {
            if (out.open++ == 0) out.firstOpen = {edges[n].a, edges[n].b};
        } else if (m - n > 2) {
            ++out.nonManifold;
        }
        n = m;
    }
    return out;
}

void writeObj(const std::filesystem::path& path, const std::vector<Vec3d>& vertices,
              const std::vector<std::array<uint32_t, 3>>& triangles, const std::vector<std::array<uint32_t, 4>>& quads,
              const std::vector<Vec3d>& normals, UpAxis up)
{
    if (!normals.empty() && normals.size() != vertices.size())
        throw std::invalid_argument("writeObj: " + std::to_string(normals.size()) + " normals for " +
                                    std::to_string(vertices.size()) + " vertices");
    writeFileAtomically(path, [&](std::ostream& out) {
        out << "# fabsim liquid surface, up axis " << upAxisName(up) << "\n";
        char buf[128];
        const auto line = [&](const char* tag, const Vec3d& sceneValue, const char* format) {
            const Vec3d v = toFile(up, sceneValue);
            const int n = std::snprintf(buf, sizeof buf, format, tag, v[0], v[1], v[2]);
            out.write(buf, n);
        };
        for (const Vec3d& v : vertices) line("v", v, "%s %.6g %.6g %.6g\n");
        for (const Vec3d& v : normals) line("vn", v, "%s %.4f %.4f %.4f\n");
        const auto index = [&](uint32_t i) {
            const int n = normals.empty() ? std::snprintf(buf, sizeof buf, " %u", i + 1)
                                          : std::snprintf(buf, sizeof buf, " %u//%u", i + 1, i + 1);
            out.write(buf, n);
        };
        for (const auto& t : triangles) {
            out << 'f';
            for (uint32_t i : t) index(i);
            out << '\n';
        }
        for (const auto& q : quads) {
            out << 'f';
            for (uint32_t i : q) index(i);
            out << '\n';
        }
    });
}

} // namespace fabsim::io
