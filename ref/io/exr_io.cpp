// OpenEXR reading and writing through the Imf scanline API; writes go to a temporary name, then rename.
#include "ref/io/exr_io.h"

#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfVersion.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "ref/core/error.h"

namespace bdpm {

namespace {

[[noreturn]] void failExrWrite(const std::string& path, const std::string& temporary,
                               const std::string& reason) {
    std::remove(temporary.c_str());
    throw std::runtime_error("cannot write " + path + ": " + reason);
}

}  // namespace

const std::vector<float>& ExrImage::channel(const std::string& name, const std::string& path) const {
    const auto found = channels.find(name);
    if (found != channels.end()) return found->second;
    std::string available;
    for (const auto& entry : channels) available += (available.empty() ? "" : ", ") + entry.first;
    throw InputError(path, 0, "no channel '" + name + "' (has: " + available + ")");
}

void ExrImage::requireSize(int expectedWidth, int expectedHeight, const std::string& expectedFrom,
                           const std::string& path) const {
    if (width == expectedWidth && height == expectedHeight) return;
    throw InputError(path, 0,
                     "image is " + std::to_string(width) + "x" + std::to_string(height) + " but " +
                         expectedFrom + " is " + std::to_string(expectedWidth) + "x" +
                         std::to_string(expectedHeight));
}

void writeExr(const std::string& path, const ExrImage& image) {
    // The temporary lives in the target's folder so that rename() cannot cross file systems.
    const std::string temporary = path + ".tmp-" + std::to_string(static_cast<long>(::getpid()));
    if (image.width <= 0 || image.height <= 0) {
        failExrWrite(path, temporary,
                     "invalid size " + std::to_string(image.width) + "x" + std::to_string(image.height));
    }
    if (image.channels.empty()) failExrWrite(path, temporary, "no channels");
    const size_t pixelCount = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
    for (const auto& [name, values] : image.channels) {
        if (name.empty()) failExrWrite(path, temporary, "empty channel name");
        if (values.size() != pixelCount) {
            failExrWrite(path, temporary,
                         "channel '" + name + "' has " + std::to_string(values.size()) +
                             " values, expected " + std::to_string(pixelCount));
        }
    }
    try {
        Imf::Header header(image.width, image.height);
        header.compression() = Imf::ZIP_COMPRESSION;
        for (const auto& [name, value] : image.attributes) header.insert(name, Imf::StringAttribute(value));
        Imf::FrameBuffer frameBuffer;
        for (const auto& [name, values] : image.channels) {
            header.channels().insert(name, Imf::Channel(Imf::FLOAT));
            frameBuffer.insert(name, Imf::Slice::Make(Imf::FLOAT, values.data(), header.dataWindow()));
        }
        // The file is closed when it goes out of scope, before the rename.
        {
            Imf::OutputFile file(temporary.c_str(), header);
            file.setFrameBuffer(frameBuffer);
            file.writePixels(image.height);
        }
    } catch (const std::exception& error) {
        failExrWrite(path, temporary, error.what());
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
        failExrWrite(path, temporary, std::strerror(errno));
}

ExrImage readExr(const std::string& path) {
    // Give plain reasons for the common failures before OpenEXR sees the file.
    {
        std::ifstream probe(path, std::ios::binary);
        if (!probe) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
        char magic[4] = {};
        probe.read(magic, sizeof(magic));
        if (probe.gcount() != sizeof(magic) || !Imf::isImfMagic(magic))
            throw InputError(path, 0, "not an OpenEXR file");
    }
    try {
        Imf::InputFile file(path.c_str());
        const Imf::Header& header = file.header();
        const Imath::Box2i& dataWindow = header.dataWindow();
        const int64_t width = static_cast<int64_t>(dataWindow.max.x) - dataWindow.min.x + 1;
        const int64_t height = static_cast<int64_t>(dataWindow.max.y) - dataWindow.min.y + 1;
        if (width <= 0 || height <= 0 || width > INT32_MAX || height > INT32_MAX) {
            throw InputError(path, 0, "invalid data window");
        }
        if (!file.isComplete()) throw InputError(path, 0, "truncated or incomplete OpenEXR file");

        ExrImage image;
        image.width = static_cast<int>(width);
        image.height = static_cast<int>(height);
        const size_t pixelCount = static_cast<size_t>(width) * static_cast<size_t>(height);
        // HALF and UINT channels are converted to FLOAT by the library when read into FLOAT slices.
        Imf::FrameBuffer frameBuffer;
        for (auto channel = header.channels().begin(); channel != header.channels().end(); ++channel) {
            if (channel.channel().xSampling != 1 || channel.channel().ySampling != 1) {
                throw InputError(path, 0, std::string("channel '") + channel.name() + "' is subsampled");
            }
            std::vector<float>& values = image.channels[channel.name()];
            values.assign(pixelCount, 0.0f);
            frameBuffer.insert(channel.name(), Imf::Slice::Make(Imf::FLOAT, values.data(), dataWindow));
        }
        file.setFrameBuffer(frameBuffer);
        file.readPixels(dataWindow.min.y, dataWindow.max.y);

        for (auto attribute = header.begin(); attribute != header.end(); ++attribute) {
            const auto* text = dynamic_cast<const Imf::StringAttribute*>(&attribute.attribute());
            if (text != nullptr) image.attributes[attribute.name()] = text->value();
        }
        return image;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& error) {
        throw InputError(path, 0, std::string("cannot read OpenEXR file: ") + error.what());
    }
}

}  // namespace bdpm
