/// @brief PNG encode/decode with libpng's simplified API.
#include "fabsim/io/Png.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"

#include <png.h>

namespace fabsim::io {

void writePng(const std::filesystem::path& path, const Image& image)
{
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    png.width = png_uint_32(image.width);
    png.height = png_uint_32(image.height);
    png.format = PNG_FORMAT_RGB;
    AtomicPath out(path);
    if (!png_image_write_to_file(&png, out.temporary().c_str(), 0, image.rgb.data(), 0, nullptr))
        throw IoError("cannot write " + path.string() + ": " + png.message);
    out.commit();
}

Image readPng(const std::filesystem::path& path)
{
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.c_str())) throw IoError("cannot read " + path.string() + ": " + png.message);
    png.format = PNG_FORMAT_RGB;
    Image image;
    image.width = int(png.width);
    image.height = int(png.height);
    image.rgb.resize(PNG_IMAGE_SIZE(png));
    if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr))
        throw IoError("cannot decode " + path.string() + ": " + png.message);
    return image;
}

} // namespace fabsim::io
