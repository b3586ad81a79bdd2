/* oiio_shim.cpp — the only C++ in photond: a small C API (pm_oiio.h) over OpenImageIO 2.4 for
 * 8-bit image files (PNG, JPEG... chosen by extension), in-memory PNG encoding, and reading
 * any image OIIO knows as float RGB (8/16-bit data sRGB-decoded to linear). Every entry point
 * catches all exceptions: nothing C++ escapes to the C callers. Owns no state between calls. */
#include "pm_oiio.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

#include "pm_limits.h"

namespace {

void set_msg(char *msg, size_t msglen, const std::string &s)
{
    if (msg && msglen) std::snprintf(msg, msglen, "%s", s.c_str());
}

std::string or_unknown(const std::string &s)
{
    return s.empty() ? std::string("unknown OpenImageIO error") : s;
}

/* Writes w*h RGB8 through an ImageOutput that is already created (and, for memory output,
 * given its proxy). Returns an empty string on success, else the error. */
std::string write_rgb8(OIIO::ImageOutput &out, const std::string &name, int w, int h, const unsigned char *px)
{
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    if (!out.open(name, spec)) return or_unknown(out.geterror());
    if (!out.write_image(OIIO::TypeDesc::UINT8, px)) {
        std::string e = or_unknown(out.geterror());
        out.close();
        return e;
    }
    if (!out.close()) return or_unknown(out.geterror());
    return std::string();
}

bool dims_ok(int w, int h)
{
    return w > 0 && h > 0 && w <= PM_MAX_IMAGE_SIDE && h <= PM_MAX_IMAGE_SIDE && (long long)w * h <= PM_MAX_PIXELS;
}

/* sRGB electro-optical transfer function (IEC 61966-2-1): encoded [0,1] -> linear. */
float srgb_to_linear(float c)
{
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

bool is_float_type(OIIO::TypeDesc t)
{
    return t.basetype == OIIO::TypeDesc::FLOAT || t.basetype == OIIO::TypeDesc::HALF ||
           t.basetype == OIIO::TypeDesc::DOUBLE;
}

bool equals_ci(const std::string &a, const char *b)
{
    return a.size() == std::strlen(b) && strncasecmp(a.c_str(), b, a.size()) == 0;
}

} // namespace

extern "C" int pm_oiio_write_rgb8(const char *path, int w, int h, const unsigned char *px, char *msg, size_t msglen)
{
    try {
        if (!path || !px || !dims_ok(w, h)) {
            set_msg(msg, msglen, "invalid image to write");
            return -1;
        }
        auto out = OIIO::ImageOutput::create(path);
        if (!out) {
            set_msg(msg, msglen, "no image writer for '" + std::string(path) + "': " + or_unknown(OIIO::geterror()));
            return -1;
        }
        std::string e = write_rgb8(*out, path, w, h, px);
        if (!e.empty()) {
            set_msg(msg, msglen, e);
            return -1;
        }
        return 0;
    } catch (const std::exception &ex) {
        set_msg(msg, msglen, std::string("OpenImageIO: ") + ex.what());
    } catch (...) {
        set_msg(msg, msglen, "OpenImageIO: unknown exception");
    }
    return -1;
}

extern "C" int pm_oiio_read_rgbf(const char *path, int *w, int *h, float **px, char *msg, size_t msglen)
{
    if (px) *px = nullptr;
    float *buf = nullptr;
    try {
        if (!path || !w || !h || !px) {
            set_msg(msg, msglen, "invalid arguments");
            return -1;
        }
        auto in = OIIO::ImageInput::open(path);
        if (!in) {
            set_msg(msg, msglen, or_unknown(OIIO::geterror()));
            return -1;
        }
        const OIIO::ImageSpec &spec = in->spec();
        int iw = spec.width, ih = spec.height, nch = spec.nchannels;
        if (!dims_ok(iw, ih) || nch < 1) {
            set_msg(msg, msglen, "image size " + std::to_string(iw) + "x" + std::to_string(ih) + " with " +
                                     std::to_string(nch) + " channels is empty or exceeds the limits");
            in->close();
            return -1;
        }
        int rch = nch >= 3 ? 3 : 1; /* RGB, or grey replicated */
        size_t n = (size_t)iw * (size_t)ih;
        std::vector<float> tmp(n * (size_t)rch);
        if (!in->read_image(0, 0, 0, rch, OIIO::TypeDesc::FLOAT, tmp.data())) {
            set_msg(msg, msglen, or_unknown(in->geterror()));
            in->close();
            return -1;
        }
        /* Integer formats hold display-encoded values unless the file says it is linear. */
        std::string cs = spec.get_string_attribute("oiio:ColorSpace");
        bool decode = !is_float_type(spec.format) && !equals_ci(cs, "linear") && !equals_ci(cs, "scene_linear");
        in->close();

        buf = static_cast<float *>(std::malloc(n * 3 * sizeof(float)));
        if (!buf) {
            set_msg(msg, msglen, "out of memory");
            return -1;
        }
        for (size_t i = 0; i < n; i++)
            for (int c = 0; c < 3; c++) {
                float v = tmp[i * (size_t)rch + (rch == 3 ? c : 0)];
                buf[i * 3 + c] = decode ? srgb_to_linear(v) : v;
            }
        *w = iw;
        *h = ih;
        *px = buf;
        return 0;
    } catch (const std::exception &ex) {
        set_msg(msg, msglen, std::string("OpenImageIO: ") + ex.what());
    } catch (...) {
        set_msg(msg, msglen, "OpenImageIO: unknown exception");
    }
    std::free(buf);
    if (px) *px = nullptr;
    return -1;
}

/* Fallback for writers without I/O proxy support: a private temporary file read back. */
static std::string encode_via_file(int w, int h, const unsigned char *px, std::vector<unsigned char> &data)
{
    char name[] = "/tmp/photond-png-XXXXXX.png";
    int fd = mkstemps(name, 4);
    if (fd < 0) return std::string("cannot create a temporary file: ") + std::strerror(errno);
    close(fd);
    std::string e;
    auto out = OIIO::ImageOutput::create(name);
    if (!out) e = or_unknown(OIIO::geterror());
    else e = write_rgb8(*out, name, w, h, px);
    if (e.empty()) {
        FILE *fp = std::fopen(name, "rb");
        if (!fp) e = std::string("cannot reopen the temporary file: ") + std::strerror(errno);
        else {
            unsigned char chunk[65536];
            size_t got;
            while ((got = std::fread(chunk, 1, sizeof chunk, fp)) > 0) data.insert(data.end(), chunk, chunk + got);
            if (std::ferror(fp)) e = "error reading the temporary file";
            std::fclose(fp);
        }
    }
    unlink(name);
    return e;
}

extern "C" int pm_oiio_encode_png(int w, int h, const unsigned char *px, unsigned char **buf, size_t *len, char *msg,
                                  size_t msglen)
{
    if (buf) *buf = nullptr;
    if (len) *len = 0;
    try {
        if (!px || !buf || !len || !dims_ok(w, h)) {
            set_msg(msg, msglen, "invalid image to encode");
            return -1;
        }
        std::vector<unsigned char> data;
        std::string e;
        /* Declared before the writer so the writer (which points at it) is destroyed first. */
        OIIO::Filesystem::IOVecOutput vec(data);
        auto out = OIIO::ImageOutput::create("png");
        if (!out) e = or_unknown(OIIO::geterror());
        else if (out->supports("ioproxy")) {
            if (!out->set_ioproxy(&vec)) e = or_unknown(out->geterror());
            else e = write_rgb8(*out, "memory.png", w, h, px);
            out.reset();
        } else {
            out.reset();
            e = encode_via_file(w, h, px, data);
        }
        if (!e.empty()) {
            set_msg(msg, msglen, e);
            return -1;
        }
        if (data.empty()) {
            set_msg(msg, msglen, "PNG encoder produced no data");
            return -1;
        }
        unsigned char *b = static_cast<unsigned char *>(std::malloc(data.size()));
        if (!b) {
            set_msg(msg, msglen, "out of memory");
            return -1;
        }
        std::memcpy(b, data.data(), data.size());
        *buf = b;
        *len = data.size();
        return 0;
    } catch (const std::exception &ex) {
        set_msg(msg, msglen, std::string("OpenImageIO: ") + ex.what());
    } catch (...) {
        set_msg(msg, msglen, "OpenImageIO: unknown exception");
    }
    return -1;
}
