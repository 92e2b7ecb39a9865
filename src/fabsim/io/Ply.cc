/// @brief PLY writer (binary_little_endian 1.0).
#include "fabsim/io/Ply.h"

#include "fabsim/io/AtomicFile.h"

#include <bit>
#include <ostream>

namespace fabsim::io {

void writeParticlesPly(const std::filesystem::path& path, const std::vector<Vec3d>& positions,
                       const std::vector<Vec3d>& velocities)
{
    static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
    writeFileAtomically(path, [&](std::ostream& out) {
        out << "ply\nformat binary_little_endian 1.0\ncomment fabsim particles\n"
            << "element vertex " << positions.size() << "\n"
            << "property float x\nproperty float y\nproperty float z\n"
            << "property float vx\nproperty float vy\nproperty float vz\nend_header\n";
        std::vector<float> row(6);
        for (size_t n = 0; n < positions.size(); ++n) {
            for (int a = 0; a < 3; ++a) {
                row[size_t(a)] = float(positions[n][a]);
                row[size_t(a) + 3] = n < velocities.size() ? float(velocities[n][a]) : 0.f;
            }
            out.write(reinterpret_cast<const char*>(row.data()), std::streamsize(row.size() * sizeof(float)));
        }
    }, true);
}

} // namespace fabsim::io
