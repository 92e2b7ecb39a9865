/// @brief 8-bit RGB PNG images via libpng.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace fabsim::io {

struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb; ///< row-major, top row first, 3 bytes per pixel
};

void writePng(const std::filesystem::path& path, const Image& image);
/// Read an RGB(A) PNG (alpha dropped); used by tests to check previews.
Image readPng(const std::filesystem::path& path);

} // namespace fabsim::io
