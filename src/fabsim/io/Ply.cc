/// @brief PLY point clouds: writer (binary_little_endian 1.0) and reader (ascii, binary_little_endian).
#include "fabsim/io/Ply.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>

namespace fabsim::io {

namespace {

template <typename T>
char* put(char* at, T value)
{
    std::memcpy(at, &value, sizeof(T));
    return at + sizeof(T);
}

} // namespace

void writeParticlesPly(const std::filesystem::path& path, const ParticleAttributes& particles, UpAxis up)
{
    static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
    particles.checkSizes();
    const size_t count = particles.position.size();
    const bool narrowIds = particles.idsFitInt32();
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment fabsim particles, up axis " +
                         std::string(upAxisName(up)) + "\nelement vertex " + std::to_string(count) + "\n" +
                         "property float x\nproperty float y\nproperty float z\n" +
                         "property float vx\nproperty float vy\nproperty float vz\n";
    size_t rowBytes = 6 * sizeof(float);
    const auto property = [&](bool on, const char* type, const char* name, size_t bytes) {
        if (!on) return;
        header += std::string("property ") + type + " " + name + "\n";
        rowBytes += bytes;
    };
    property(!particles.id.empty(), narrowIds ? "int" : "double", "id", narrowIds ? 4 : 8);
    property(!particles.age.empty(), "float", "age", 4);
    property(!particles.fab.empty(), "int", "fab", 4);
    property(!particles.speed.empty(), "float", "speed", 4);
    property(!particles.vorticity.empty(), "float", "vorticity", 4);
    header += "end_header\n";
    writeFileAtomically(path, [&](std::ostream& out) {
        out << header;
        // Rows go out in blocks of a fixed size (one buffer for the whole file).
        constexpr size_t kBlockRows = 16384;
        std::vector<char> block(std::min(count, kBlockRows) * rowBytes);
        for (size_t begin = 0; begin < count; begin += kBlockRows) {
            const size_t end = std::min(count, begin + kBlockRows);
            char* at = block.data();
            for (size_t n = begin; n < end; ++n) {
                const Vec3d x = toFile(up, particles.position[n]), v = toFile(up, particles.velocity[n]);
                for (int a = 0; a < 3; ++a) at = put(at, float(x[a]));
                for (int a = 0; a < 3; ++a) at = put(at, float(v[a]));
                if (!particles.id.empty())
                    at = narrowIds ? put(at, int32_t(particles.id[n])) : put(at, double(particles.id[n]));
                if (!particles.age.empty()) at = put(at, particles.age[n]);
                if (!particles.fab.empty()) at = put(at, particles.fab[n]);
                if (!particles.speed.empty()) at = put(at, particles.speed[n]);
                if (!particles.vorticity.empty()) at = put(at, particles.vorticity[n]);
            }
            out.write(block.data(), std::streamsize(at - block.data()));
        }
    }, true);
}

namespace {

struct PlyProperty {
    std::string name;
    int bytes = 0;
    char kind = 'f'; ///< 'f' float, 'i' signed, 'u' unsigned
};

const std::map<std::string, std::pair<int, char>>& plyTypes()
{
    static const std::map<std::string, std::pair<int, char>> types = {
        {"char", {1, 'i'}},   {"int8", {1, 'i'}},    {"uchar", {1, 'u'}},  {"uint8", {1, 'u'}},
        {"short", {2, 'i'}},  {"int16", {2, 'i'}},   {"ushort", {2, 'u'}}, {"uint16", {2, 'u'}},
        {"int", {4, 'i'}},    {"int32", {4, 'i'}},   {"uint", {4, 'u'}},   {"uint32", {4, 'u'}},
        {"float", {4, 'f'}},  {"float32", {4, 'f'}}, {"double", {8, 'f'}}, {"float64", {8, 'f'}}};
    return types;
}

double decode(const char* bytes, const PlyProperty& p)
{
    switch (p.kind) {
    case 'f': {
        if (p.bytes == 4) return double(std::bit_cast<float>(std::array<char, 4>{bytes[0], bytes[1], bytes[2], bytes[3]}));
        double d;
        std::memcpy(&d, bytes, 8);
        return d;
    }
    case 'i': {
        int64_t v = 0;
        std::memcpy(&v, bytes, size_t(p.bytes));
        const int shift = 64 - 8 * p.bytes;
        return double((v << shift) >> shift); // sign-extend
    }
    default: {
        uint64_t v = 0;
        std::memcpy(&v, bytes, size_t(p.bytes));
        return double(v);
    }
    }
}

} // namespace

void readParticlesPly(const std::filesystem::path& path, std::vector<Vec3d>& positions, std::vector<Vec3d>& velocities,
                      UpAxis up)
{
    static_assert(std::endian::native == std::endian::little, "PLY reader assumes a little-endian host");
    const std::string where = path.string();
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(where, "file not found (relative paths are relative to the scene file)");
    std::string line;
    if (!std::getline(in, line) || line.rfind("ply", 0) != 0) throw InputError(where, "not a PLY file (no \"ply\" magic line)");
    std::string format;
    size_t count = 0;
    bool inVertex = false, sawVertex = false;
    std::vector<PlyProperty> props;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream words(line);
        std::string word;
        words >> word;
        if (word == "end_header") break;
        if (word == "format") words >> format;
        else if (word == "element") {
            std::string name;
            words >> name;
            if (sawVertex) {
                inVertex = false;
                continue; // elements after the vertices are not read
            }
            if (name != "vertex") throw InputError(where, "element \"" + name + "\" comes before \"vertex\"; write the vertices first");
            words >> count;
            inVertex = sawVertex = true;
        } else if (word == "property" && inVertex) {
            std::string type, name;
            words >> type >> name;
            if (type == "list") throw InputError(where, "vertex property lists are not supported (property \"" + line + "\")");
            const auto t = plyTypes().find(type);
            if (t == plyTypes().end()) throw InputError(where, "unknown PLY property type \"" + type + "\"");
            props.push_back({name, t->second.first, t->second.second});
        }
    }
    if (!in) throw InputError(where, "the header has no end_header line");
    if (format != "ascii" && format != "binary_little_endian")
        throw InputError(where, "PLY format \"" + format + "\" is not supported; write ascii or binary_little_endian");
    const auto find = [&](std::initializer_list<const char*> names) -> int {
        for (const char* n : names)
            for (size_t p = 0; p < props.size(); ++p)
                if (props[p].name == n) return int(p);
        return -1;
    };
    const std::array<int, 6> column = {find({"x"}),  find({"y"}),  find({"z"}), find({"vx", "velocity_x"}),
                                       find({"vy", "velocity_y"}), find({"vz", "velocity_z"})};
    for (int c = 0; c < 6; ++c)
        if (column[size_t(c)] < 0) {
            std::string have;
            for (const PlyProperty& p : props) have += (have.empty() ? "" : " ") + p.name;
            throw InputError(where, std::string("the vertices have no ") + (c < 3 ? "position x y z" : "velocity vx vy vz") +
                                        " (properties: " + (have.empty() ? "none" : have) + ")");
        }
    std::vector<int> offset(props.size() + 1, 0);
    for (size_t p = 0; p < props.size(); ++p) offset[p + 1] = offset[p] + props[p].bytes;
    // The vertex count of the header against the bytes after it (a row takes its properties'
    // bytes, or in ASCII at least a digit and a separator each, the last row's last value needing
    // none): a damaged header must not ask for more memory than the file could fill.
    const std::streampos dataStart = in.tellg();
    in.seekg(0, std::ios::end);
    const double bytesLeft = double(in.tellg() - dataStart);
    in.seekg(dataStart);
    const double rowBytes = format == "ascii" ? 2.0 * double(props.size()) : double(offset.back());
    if (double(count) * rowBytes - (format == "ascii" && count > 0 ? 1.0 : 0.0) > bytesLeft)
        throw InputError(where, "the header declares " + std::to_string(count) + " vertices, but the " +
                                    std::to_string(int64_t(bytesLeft)) + " bytes after it hold at most " +
                                    std::to_string(int64_t(bytesLeft / std::max(rowBytes, 1.0))) +
                                    "; the file is cut short or its header is damaged: export it again");
    positions.assign(count, Vec3d(0.0));
    velocities.assign(count, Vec3d(0.0));
    std::vector<char> row(size_t(offset.back()));
    std::vector<double> values(props.size());
    std::string token;
    for (size_t n = 0; n < count; ++n) {
        if (format == "ascii") {
            for (size_t p = 0; p < props.size() && in >> token; ++p) {
                char* end = nullptr;
                values[p] = std::strtod(token.c_str(), &end);
                if (end == token.c_str() || *end != '\0')
                    throw InputError(where, "vertex " + std::to_string(n) + ": \"" + token + "\" is not a number (property " +
                                                props[p].name + ")");
            }
        } else {
            in.read(row.data(), std::streamsize(row.size()));
            for (size_t p = 0; p < props.size(); ++p) values[p] = decode(row.data() + offset[p], props[p]);
        }
        if (!in) throw InputError(where, "the file ends after " + std::to_string(n) + " of " + std::to_string(count) + " vertices");
        for (int c = 0; c < 6; ++c)
            if (const double v = values[size_t(column[size_t(c)])]; !std::isfinite(v))
                throw InputError(where, "vertex " + std::to_string(n) + ": its " + props[size_t(column[size_t(c)])].name + " is " +
                                            std::to_string(v) + "; give finite positions (m) and velocities (m/s)");
        for (int a = 0; a < 3; ++a) {
            positions[n][a] = values[size_t(column[size_t(a)])];
            velocities[n][a] = values[size_t(column[size_t(a + 3)])];
        }
        positions[n] = fromFile(up, positions[n]);
        velocities[n] = fromFile(up, velocities[n]);
    }
    if (count == 0) throw InputError(where, "the file holds no vertices");
}

} // namespace fabsim::io
