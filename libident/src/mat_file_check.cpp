#include "spm/ident/mat_file_check.h"

#include <fmt/format.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "spm/sim/errors.h"

// Written by hand: matio (the reader) has no validating pass, and no Debian library checks a
// Level-5 MAT-file's structure; this walks the element tags only (no data is decoded).
namespace spm::ident {
namespace {

constexpr uint32_t kMiInt8 = 1, kMiInt32 = 5, kMiUint32 = 6, kMiMatrix = 14, kMiCompressed = 15;
constexpr uint32_t kClassCell = 1, kClassStruct = 2, kClassObject = 3, kClassSparse = 5, kClassOpaque = 17;
constexpr int kMaxDepth = 64;  // nesting of structs/cells; deeper is treated as corrupt

struct Reader {
  const std::string& path;
  bool swap;
  long long inflated = 0;

  uint32_t U32(const uint8_t* p) const {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return swap ? __builtin_bswap32(v) : v;
  }

  [[noreturn]] void Corrupt(const std::string& what, long long offset, const std::string& value) const {
    throw InputError("corrupt .mat file (" + what + ")", fmt::format("{} byte {}", path, offset), value);
  }

  /// One data element at [p, end): returns its type, data pointer and byte count, and advances p
  /// past it (8-byte padding except after compressed elements). `base` gives file offsets.
  struct Element {
    uint32_t type;
    const uint8_t* data;
    uint32_t bytes;
  };
  Element Next(const uint8_t*& p, const uint8_t* end, const uint8_t* base, long long base_offset) const {
    const long long at = base_offset + (p - base);
    if (end - p < 8) Corrupt("element tag cut off", at, fmt::format("{} bytes left", end - p));
    const uint32_t first = U32(p);
    if ((first >> 16) != 0) {  // small data element: bytes and type in one word, data in the tag
      const uint32_t bytes = first >> 16;
      if (bytes > 4) Corrupt("small element longer than 4 bytes", at, std::to_string(bytes));
      Element e{first & 0xffffu, p + 4, bytes};
      p += 8;
      return e;
    }
    const uint32_t bytes = U32(p + 4);
    if (static_cast<long long>(bytes) > end - p - 8) {
      throw InputError("truncated .mat file (an element is longer than the data left)",
                       fmt::format("{} byte {}", path, at), fmt::format("{} bytes declared, {} left", bytes, end - p - 8));
    }
    Element e{first, p + 8, bytes};
    const long long padded = first == kMiCompressed ? bytes : (bytes + 7) / 8 * 8;
    p += 8 + std::min<long long>(padded, end - p - 8);
    return e;
  }

  /// Checks one miMATRIX body [p, p + bytes).
  void Matrix(const uint8_t* p, uint32_t bytes, const uint8_t* base, long long base_offset, int depth) const {
    if (bytes == 0) return;  // an empty array
    if (depth > kMaxDepth) Corrupt("nesting deeper than 64", base_offset + (p - base), std::to_string(depth));
    const uint8_t* end = p + bytes;
    const long long at = base_offset + (p - base);
    const Element flags = Next(p, end, base, base_offset);
    if (flags.type != kMiUint32 || flags.bytes != 8) Corrupt("array flags", at, std::to_string(flags.type));
    const uint32_t cls = U32(flags.data) & 0xffu;
    if (cls == kClassOpaque) return;  // MCOS object: matio skips its contents
    const Element dims = Next(p, end, base, base_offset);
    if (dims.type != kMiInt32 || dims.bytes < 8 || dims.bytes % 4 != 0) {
      Corrupt("dimensions", at, std::to_string(dims.bytes));
    }
    long double count = 1;
    for (uint32_t k = 0; k < dims.bytes / 4; ++k) {
      const auto d = static_cast<int32_t>(U32(dims.data + 4 * k));
      if (d < 0) Corrupt("negative dimension", at, std::to_string(d));
      count *= d;
    }
    (void)Next(p, end, base, base_offset);  // array name
    if (cls == kClassSparse) return;        // dimensions of sparse arrays may be large; nzmax rules
    const long double left = static_cast<long double>(end - p);
    if (cls == kClassStruct || cls == kClassObject) {
      if (cls == kClassObject) (void)Next(p, end, base, base_offset);  // class name
      const Element len = Next(p, end, base, base_offset);
      if (len.type != kMiInt32 || len.bytes != 4) Corrupt("field name length", at, std::to_string(len.type));
      const uint32_t name_len = U32(len.data);
      const Element names = Next(p, end, base, base_offset);
      if (names.type != kMiInt8 || (name_len == 0 ? names.bytes != 0 : names.bytes % name_len != 0)) {
        Corrupt("field names", at, fmt::format("{} bytes for names of {}", names.bytes, name_len));
      }
      const long double fields = name_len == 0 ? 0 : names.bytes / name_len;
      if (count * fields * 8 > left) {
        Corrupt("more struct fields than data", at, fmt::format("{} elements x {} fields", (double)count, (double)fields));
      }
      for (long double k = 0; k < count * fields; ++k) Field(p, end, base, base_offset, depth);
    } else if (cls == kClassCell) {
      if (count * 8 > left) Corrupt("more cells than data", at, fmt::format("{} cells", (double)count));
      for (long double k = 0; k < count; ++k) Field(p, end, base, base_offset, depth);
    } else if (count > left) {
      Corrupt("more values than data", at, fmt::format("{} values in {} bytes", (double)count, (double)left));
    }
  }

  void Field(const uint8_t*& p, const uint8_t* end, const uint8_t* base, long long base_offset, int depth) const {
    const long long at = base_offset + (p - base);
    const Element e = Next(p, end, base, base_offset);
    if (e.type != kMiMatrix) Corrupt("struct field or cell is not a matrix", at, std::to_string(e.type));
    Matrix(e.data, e.bytes, base, base_offset, depth + 1);
  }

  /// Inflates a miCOMPRESSED element, at most kMaxInflatedBytes in all.
  std::vector<uint8_t> Inflate(const uint8_t* data, uint32_t bytes, long long at) {
    std::vector<uint8_t> out;
    z_stream z{};
    if (inflateInit(&z) != Z_OK) Corrupt("zlib init", at, "");
    z.next_in = const_cast<Bytef*>(data);
    z.avail_in = bytes;
    int rc = Z_OK;
    uint8_t chunk[1 << 16];
    while (rc != Z_STREAM_END) {
      z.next_out = chunk;
      z.avail_out = sizeof chunk;
      rc = inflate(&z, Z_NO_FLUSH);
      if (rc != Z_OK && rc != Z_STREAM_END) {
        inflateEnd(&z);
        Corrupt("compressed data", at, z.msg ? z.msg : std::to_string(rc));
      }
      out.insert(out.end(), chunk, chunk + (sizeof chunk - z.avail_out));
      if (inflated + static_cast<long long>(out.size()) > kMaxInflatedBytes) {
        inflateEnd(&z);
        Corrupt("decompresses to more than 256 MB", at, std::to_string(inflated + out.size()));
      }
      if (rc == Z_OK && z.avail_in == 0 && z.avail_out != 0) {
        inflateEnd(&z);
        throw InputError("truncated .mat file (compressed data ends early)", fmt::format("{} byte {}", path, at),
                         fmt::format("{} bytes", bytes));
      }
    }
    inflateEnd(&z);
    inflated += static_cast<long long>(out.size());
    return out;
  }
};

}  // namespace

MatFileCheck CheckMatFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open .mat file", path, "(unreadable or not a MAT file)");
  const std::vector<uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (file.size() < 128) throw InputError("not a MAT-file (shorter than its 128-byte header)", path, std::to_string(file.size()));
  MatFileCheck check;
  const bool little = file[126] == 'I' && file[127] == 'M';
  const bool big = file[126] == 'M' && file[127] == 'I';
  if (!little && !big) throw InputError("not a MAT-file (no MI/IM byte-order mark)", path, "bytes 126-127");
  const uint16_t version = little ? (file[124] | file[125] << 8) : (file[125] | file[124] << 8);
  if (version == 0x0200) {  // v7.3: an HDF5 file, parsed (and checked) by HDF5
    check.version = 73;
    return check;
  }
  if (version != 0x0100) throw InputError("not a MAT-file (unknown version)", path, fmt::format("0x{:04x}", version));
  check.version = 5;
  Reader r{path, big};
  const uint8_t* base = file.data();
  const uint8_t* p = base + 128;
  const uint8_t* end = base + file.size();
  while (end - p >= 8) {
    const long long at = p - base;
    const Reader::Element e = r.Next(p, end, base, 0);
    ++check.variables;
    if (e.type == kMiCompressed) {
      const std::vector<uint8_t> inner = r.Inflate(e.data, e.bytes, at);
      const uint8_t* q = inner.data();
      const Reader::Element m = r.Next(q, inner.data() + inner.size(), inner.data(), at);
      if (m.type == kMiMatrix) r.Matrix(m.data, m.bytes, inner.data(), at, 0);
    } else if (e.type == kMiMatrix) {
      r.Matrix(e.data, e.bytes, base, 0, 0);
    }
  }
  check.inflated_bytes = r.inflated;
  return check;
}

}  // namespace spm::ident
