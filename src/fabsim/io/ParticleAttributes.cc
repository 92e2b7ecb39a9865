/// @brief Size checks of the particle attribute views handed to the writers.
#include "fabsim/io/ParticleAttributes.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace fabsim::io {

void ParticleAttributes::checkSizes() const
{
    const size_t n = position.size();
    const auto check = [n](size_t size, const char* name, bool optional) {
        if (size != n && !(optional && size == 0))
            throw std::invalid_argument(std::string("particle attribute \"") + name + "\" holds " + std::to_string(size) +
                                        " values for " + std::to_string(n) + " particles");
    };
    check(velocity.size(), "v", false);
    check(id.size(), "id", true);
    check(age.size(), "age", true);
    check(fab.size(), "fab", true);
    check(speed.size(), "speed", true);
    check(vorticity.size(), "vorticity", true);
}

bool ParticleAttributes::idsFitInt32() const
{
    return std::all_of(id.begin(), id.end(), [](int64_t v) {
        return v >= std::numeric_limits<int32_t>::min() && v <= std::numeric_limits<int32_t>::max();
    });
}

} // namespace fabsim::io
