// PNG output of Render.h through libpng.
#include <vdbseg/Render.h>

#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>

#include "CannotWrite.h"

#include <png.h>

#include <cstdio>
#include <string>

namespace vdbseg {

namespace {

/// libpng reports errors by longjmp: the message is kept here, in plain
/// memory, because no C++ object may be live across the jump.
struct PngFailure
{
    char message[256];
};

void onPngError(png_structp png, png_const_charp message)
{
    auto* failure = static_cast<PngFailure*>(png_get_error_ptr(png));
    std::snprintf(failure->message, sizeof failure->message, "%s", message);
    png_longjmp(png, 1);
}

void onPngWarning(png_structp, png_const_charp) {}

/// Writes @a image to @a file; false (and @a failure's message) on error.
/// Only trivially destructible objects live between setjmp and longjmp.
bool writePngStream(std::FILE* file, const RgbImage& image, PngFailure* failure)
{
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, failure, onPngError, onPngWarning);
    if (png == nullptr) {
        std::snprintf(failure->message, sizeof failure->message, "out of memory");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (info == nullptr) {
        png_destroy_write_struct(&png, nullptr);
        std::snprintf(failure->message, sizeof failure->message, "out of memory");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_init_io(png, file);
    png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
                 static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    const std::size_t rowBytes = 3 * static_cast<std::size_t>(image.width);
    for (int y = 0; y < image.height; ++y) {
        // libpng's row pointer is not const, but writing does not modify it.
        png_write_row(png, const_cast<png_bytep>(image.pixels.data() + y * rowBytes));
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

} // namespace

void writePng(const RgbImage& image, const std::filesystem::path& path)
{
    if (image.width < 1 || image.height < 1 ||
        image.pixels.size() != 3 * static_cast<std::size_t>(image.width) * image.height) {
        throw ParameterError(path.string() + ": the image is empty or its pixels do not match its " +
                             std::to_string(image.width) + "x" + std::to_string(image.height) +
                             " size");
    }
    writeFileAtomically(path, [&](const std::filesystem::path& temporary) {
        std::FILE* file = std::fopen(temporary.c_str(), "wb");
        if (file == nullptr) {
            throw detail::cannotWrite(path);
        }
        PngFailure failure{};
        const bool written = writePngStream(file, image, &failure);
        const bool closed = std::fclose(file) == 0;
        if (!written) throw Error(path.string() + ": cannot write PNG (" + failure.message + ")");
        if (!closed) throw detail::cannotWrite(path);
    });
}

} // namespace vdbseg
