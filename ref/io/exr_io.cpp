// OpenEXR writing through the Imf scanline API (into memory, then writeFileAtomic) and reading through
// OpenEXRCore, whose header checks and allocator hook bound what a malformed file can make us allocate.
#include "ref/io/exr_io.h"

#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfVersion.h>
#include <openexr.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/json.h"

namespace bdpm {

namespace {

[[noreturn]] void failExrWrite(const std::string& path, const std::string& reason) {
    throw std::runtime_error("cannot write " + path + ": " + reason);
}

// The encoded file in memory, so that it reaches the disk through writeFileAtomic like every output.
class MemoryOutputStream : public Imf::OStream {
public:
    explicit MemoryOutputStream(const std::string& name) : Imf::OStream(name.c_str()) {}
    void write(const char c[], int n) override {
        const size_t count = static_cast<size_t>(n);
        if (bytes_.size() < position_ + count) bytes_.resize(position_ + count);
        std::memcpy(&bytes_[position_], c, count);
        position_ += count;
    }
    uint64_t tellp() override { return position_; }
    void seekp(uint64_t position) override { position_ = static_cast<size_t>(position); }
    const std::string& bytes() const { return bytes_; }

private:
    std::string bytes_;
    size_t position_ = 0;
};

// Decoded FLOAT samples may exceed the file's bytes by at most this factor: deflate expands at most 1032:1
// (ZIP, and PXR24's 24-bit floats after it: x 4/3), and a HALF sample doubles when read as FLOAT. A file
// that decodes to at most kDecodedBytesFloor is read whatever its ratio.
constexpr double kMaxExpansion = 4096;
constexpr double kDecodedBytesFloor = 64.0 * (1 << 20);
// The most a file of byteCount bytes may decode to.
double decodedBytesAllowed(uint64_t byteCount) {
    return std::max(kDecodedBytesFloor, kMaxExpansion * static_cast<double>(byteCount));
}
// What OpenEXRCore may allocate: the header's attributes and the chunk offset table are in the file (a few
// bookkeeping bytes per file byte), and its decoding buffers (packed, unpacked, two scratch) hold one chunk
// each, at most the whole image.
constexpr double kCoreBytesPerFileByte = 64;
constexpr double kCoreBuffersPerImage = 4;

// OpenEXRCore's allocator counts against a budget (its allocator takes no user data; a read runs on one
// thread), and its error handler keeps the last message.
struct CoreReadState {
    double budget = 0;
    double allocated = 0;
    bool overBudget = false;
    std::string message;
};
thread_local CoreReadState* coreReadState = nullptr;

void* budgetedAllocate(size_t bytes) {
    CoreReadState* state = coreReadState;
    if (state != nullptr) {
        state->allocated += static_cast<double>(bytes);
        if (state->allocated > state->budget) {
            state->overBudget = true;
            return nullptr;
        }
    }
    return std::malloc(bytes);
}

void releaseAllocation(void* memory) { std::free(memory); }

void keepCoreMessage(exr_const_context_t, exr_result_t, const char* message) {
    if (coreReadState != nullptr && message != nullptr) coreReadState->message = message;
}

struct MemoryFile {
    const std::string* bytes;
};

int64_t readMemory(exr_const_context_t, void* userData, void* buffer, uint64_t size, uint64_t offset,
                   exr_stream_error_func_ptr_t) {
    const std::string& bytes = *static_cast<MemoryFile*>(userData)->bytes;
    if (offset >= bytes.size()) return 0;
    const uint64_t available = std::min<uint64_t>(size, bytes.size() - offset);
    std::memcpy(buffer, bytes.data() + offset, available);
    return static_cast<int64_t>(available);
}

int64_t memorySize(exr_const_context_t, void* userData) {
    return static_cast<int64_t>(static_cast<MemoryFile*>(userData)->bytes->size());
}

// One reading context of OpenEXRCore, closed on every path out.
class CoreReader {
public:
    CoreReader(const std::string& name, uint64_t byteCount, const MemoryFile* memory) : name_(name) {
        state_.budget = kCoreBytesPerFileByte * static_cast<double>(byteCount) +
                        kCoreBuffersPerImage * decodedBytesAllowed(byteCount);
        coreReadState = &state_;
        exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
        init.error_handler_fn = keepCoreMessage;
        init.alloc_fn = budgetedAllocate;
        init.free_fn = releaseAllocation;
        init.max_image_width = kMaxExrSide;
        init.max_image_height = kMaxExrSide;
        init.max_tile_width = kMaxExrSide;
        init.max_tile_height = kMaxExrSide;
        // A damaged chunk table is an error, not a search through the file.
        init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
        if (memory != nullptr) {
            init.user_data = const_cast<MemoryFile*>(memory);
            init.read_fn = readMemory;
            init.size_fn = memorySize;
        }
        try {
            check(exr_start_read(&context_, name.c_str(), &init));
        } catch (...) {
            // No destructor runs for a constructor that throws.
            if (context_ != nullptr) exr_finish(&context_);
            coreReadState = nullptr;
            throw;
        }
    }
    ~CoreReader() {
        if (context_ != nullptr) exr_finish(&context_);
        coreReadState = nullptr;
    }
    CoreReader(const CoreReader&) = delete;
    CoreReader& operator=(const CoreReader&) = delete;

    exr_context_t context() const { return context_; }

    // Throws InputError naming the file and OpenEXR's reason unless result is success.
    void check(exr_result_t result) const {
        if (result == EXR_ERR_SUCCESS) return;
        if (state_.overBudget)
            throw InputError(name_, 0,
                             "malformed OpenEXR file: decoding it needs more memory than its size allows");
        throw InputError(name_, 0,
                         std::string("cannot read OpenEXR file: ") + exr_get_error_code_as_string(result) +
                             (state_.message.empty() ? "" : " (" + state_.message + ")"));
    }

private:
    std::string name_;
    CoreReadState state_;
    exr_context_t context_ = nullptr;
};

// Decodes one chunk into the image's FLOAT channels at pixel (column, row) of the data window, the decoder
// set up on the first chunk.
void decodeChunk(const CoreReader& reader, exr_decode_pipeline_t& decoder, const exr_chunk_info_t& chunk,
                 int64_t column, int64_t row, ExrImage& image,
                 const std::vector<std::vector<float>*>& outputs) {
    const bool first = decoder.channels == nullptr;
    reader.check(first ? exr_decoding_initialize(reader.context(), 0, &chunk, &decoder)
                       : exr_decoding_update(reader.context(), 0, &chunk, &decoder));
    if (column < 0 || row < 0 || column + chunk.width > image.width || row + chunk.height > image.height)
        reader.check(EXR_ERR_CORRUPT_CHUNK);
    for (int c = 0; c < decoder.channel_count; ++c) {
        exr_coding_channel_info_t& channel = decoder.channels[c];
        channel.user_data_type = EXR_PIXEL_FLOAT;
        channel.user_bytes_per_element = 4;
        channel.user_pixel_stride = 4;
        channel.user_line_stride = 4 * image.width;
        channel.decode_to_ptr =
            reinterpret_cast<uint8_t*>(outputs[static_cast<size_t>(c)]->data() + row * image.width + column);
    }
    if (first) reader.check(exr_decoding_choose_default_routines(reader.context(), 0, &decoder));
    reader.check(exr_decoding_run(reader.context(), 0, &decoder));
}

// The whole file through OpenEXRCore: the header is checked before anything is allocated for the pixels,
// and every allocation of the library counts against a budget proportional to the file's size.
ExrImage readWithCore(const std::string& name, uint64_t byteCount, const MemoryFile* memory) {
    const CoreReader reader(name, byteCount, memory);
    exr_context_t context = reader.context();
    int parts = 0;
    reader.check(exr_get_count(context, &parts));
    if (parts != 1) throw InputError(name, 0, "multi-part OpenEXR files are not supported");
    exr_storage_t storage = EXR_STORAGE_LAST_TYPE;
    reader.check(exr_get_storage(context, 0, &storage));
    if (storage != EXR_STORAGE_SCANLINE && storage != EXR_STORAGE_TILED)
        throw InputError(name, 0, "deep OpenEXR files are not supported");
    exr_compression_t compression = EXR_COMPRESSION_LAST_TYPE;
    reader.check(exr_get_compression(context, 0, &compression));
    if (compression == EXR_COMPRESSION_DWAA || compression == EXR_COMPRESSION_DWAB)
        throw InputError(name, 0,
                         "DWAA and DWAB compression are not supported (OpenEXRCore 3.1 cannot decode them): "
                         "save the file with ZIP or PIZ compression");
    exr_attr_box2i_t window;
    reader.check(exr_get_data_window(context, 0, &window));
    const int64_t width = static_cast<int64_t>(window.max.x) - window.min.x + 1;
    const int64_t height = static_cast<int64_t>(window.max.y) - window.min.y + 1;
    if (width <= 0 || height <= 0 || width > kMaxExrSide || height > kMaxExrSide)
        throw InputError(
            name, 0,
            "invalid data window (" + std::to_string(width) + " x " + std::to_string(height) + " pixels)");
    const exr_attr_chlist_t* channels = nullptr;
    reader.check(exr_get_channels(context, 0, &channels));
    const double decodedBytes = 4.0 * static_cast<double>(width) * static_cast<double>(height) *
                                static_cast<double>(channels->num_channels);
    if (decodedBytes > decodedBytesAllowed(byteCount))
        throw InputError(name, 0,
                         "malformed OpenEXR file: " + std::to_string(byteCount) + " bytes cannot hold " +
                             std::to_string(channels->num_channels) + " channels of " +
                             std::to_string(width) + " x " + std::to_string(height) + " pixels");

    ExrImage image;
    image.width = static_cast<int>(width);
    image.height = static_cast<int>(height);
    const size_t pixelCount = static_cast<size_t>(width) * static_cast<size_t>(height);
    // The decoder lists the channels in the header's (alphabetical) order, as exr_get_channels does.
    std::vector<std::vector<float>*> outputs;
    for (int c = 0; c < channels->num_channels; ++c) {
        const exr_attr_chlist_entry_t& entry = channels->entries[c];
        const std::string channelName(entry.name.str, static_cast<size_t>(entry.name.length));
        if (entry.x_sampling != 1 || entry.y_sampling != 1)
            throw InputError(name, 0, "channel '" + channelName + "' is subsampled");
        std::vector<float>& values = image.channels[channelName];
        if (!values.empty()) throw InputError(name, 0, "channel '" + channelName + "' appears twice");
        values.assign(pixelCount, 0.0f);
        outputs.push_back(&values);
    }

    exr_decode_pipeline_t decoder{};  // all zero, as EXR_DECODE_PIPELINE_INITIALIZER
    try {
        if (storage == EXR_STORAGE_SCANLINE) {
            int32_t linesPerChunk = 0;
            reader.check(exr_get_scanlines_per_chunk(context, 0, &linesPerChunk));
            if (linesPerChunk <= 0) reader.check(EXR_ERR_INVALID_ATTR);
            for (int64_t y = window.min.y; y <= window.max.y; y += linesPerChunk) {
                exr_chunk_info_t chunk;
                reader.check(exr_read_scanline_chunk_info(context, 0, static_cast<int>(y), &chunk));
                decodeChunk(reader, decoder, chunk, static_cast<int64_t>(chunk.start_x) - window.min.x,
                            static_cast<int64_t>(chunk.start_y) - window.min.y, image, outputs);
            }
        } else {
            uint32_t tileWidth = 0, tileHeight = 0;
            exr_tile_level_mode_t levels;
            exr_tile_round_mode_t rounding;
            reader.check(exr_get_tile_descriptor(context, 0, &tileWidth, &tileHeight, &levels, &rounding));
            if (tileWidth == 0 || tileHeight == 0) reader.check(EXR_ERR_INVALID_ATTR);
            // Level 0 holds the full-resolution image.
            for (int64_t ty = 0; ty * tileHeight < height; ++ty)
                for (int64_t tx = 0; tx * tileWidth < width; ++tx) {
                    exr_chunk_info_t chunk;
                    reader.check(exr_read_tile_chunk_info(context, 0, static_cast<int>(tx),
                                                          static_cast<int>(ty), 0, 0, &chunk));
                    // The chunk gives the tile's indices, not its pixel position.
                    decodeChunk(reader, decoder, chunk, tx * tileWidth, ty * tileHeight, image, outputs);
                }
        }
    } catch (...) {
        exr_decoding_destroy(context, &decoder);
        throw;
    }
    reader.check(exr_decoding_destroy(context, &decoder));

    int32_t attributeCount = 0;
    reader.check(exr_get_attribute_count(context, 0, &attributeCount));
    for (int32_t k = 0; k < attributeCount; ++k) {
        const exr_attribute_t* attribute = nullptr;
        reader.check(exr_get_attribute_by_index(context, 0, EXR_ATTR_LIST_FILE_ORDER, k, &attribute));
        if (attribute->type == EXR_ATTR_STRING)
            image.attributes[attribute->name] =
                std::string(attribute->string->str, static_cast<size_t>(attribute->string->length));
    }
    return image;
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
    if (image.width <= 0 || image.height <= 0)
        failExrWrite(path,
                     "invalid size " + std::to_string(image.width) + "x" + std::to_string(image.height));
    if (image.channels.empty()) failExrWrite(path, "no channels");
    const size_t pixelCount = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
    for (const auto& [name, values] : image.channels) {
        if (name.empty()) failExrWrite(path, "empty channel name");
        if (values.size() != pixelCount)
            failExrWrite(path, "channel '" + name + "' has " + std::to_string(values.size()) +
                                   " values, expected " + std::to_string(pixelCount));
    }
    MemoryOutputStream stream(path);
    try {
        Imf::Header header(image.width, image.height);
        header.compression() = Imf::ZIP_COMPRESSION;
        for (const auto& [name, value] : image.attributes) header.insert(name, Imf::StringAttribute(value));
        Imf::FrameBuffer frameBuffer;
        for (const auto& [name, values] : image.channels) {
            header.channels().insert(name, Imf::Channel(Imf::FLOAT));
            frameBuffer.insert(name, Imf::Slice::Make(Imf::FLOAT, values.data(), header.dataWindow()));
        }
        // The offset table is written when the file goes out of scope.
        Imf::OutputFile file(stream, header);
        file.setFrameBuffer(frameBuffer);
        file.writePixels(image.height);
    } catch (const std::exception& error) {
        failExrWrite(path, error.what());
    }
    writeFileAtomic(path, stream.bytes());
}

ExrImage readExr(const std::string& path) {
    // Give plain reasons for the common failures before OpenEXR sees the file.
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
    char magic[4] = {};
    probe.read(magic, sizeof(magic));
    if (probe.gcount() != sizeof(magic) || !Imf::isImfMagic(magic))
        throw InputError(path, 0, "not an OpenEXR file");
    std::error_code error;
    const uint64_t size = std::filesystem::file_size(path, error);
    if (error) throw InputError(path, 0, "cannot read: " + error.message());
    return readWithCore(path, size, nullptr);
}

ExrImage readExrBytes(const std::string& bytes, const std::string& name) {
    if (bytes.size() < 4 || !Imf::isImfMagic(bytes.data())) throw InputError(name, 0, "not an OpenEXR file");
    const MemoryFile memory{&bytes};
    return readWithCore(name, bytes.size(), &memory);
}

}  // namespace bdpm
