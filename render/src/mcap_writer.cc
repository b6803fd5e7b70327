#include "formation/render/mcap_writer.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "formation/render/render_error.h"
#include "formation/worlds/output_file.h"

namespace formation::render {
namespace {

// The format's record opcodes (spec, "Records").
enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

// Little-endian primitives, strings (u32 length + bytes) and maps (u32 byte length + entries).
void U8(std::string& out, std::uint8_t v) { out.push_back(static_cast<char>(v)); }
template <typename T>
void Le(std::string& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<char>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xff));
}
void U16(std::string& out, std::uint16_t v) { Le(out, v); }
void U32(std::string& out, std::uint32_t v) { Le(out, v); }
void U64(std::string& out, std::uint64_t v) { Le(out, v); }
void Str(std::string& out, std::string_view s) {
  U32(out, static_cast<std::uint32_t>(s.size()));
  out.append(s);
}
void StringMap(std::string& out, const std::map<std::string, std::string>& m) {
  std::string body;
  for (const auto& [k, v] : m) Str(body, k), Str(body, v);
  Str(out, body);
}

// opcode, u64 content length, content.
std::string Record(Op op, const std::string& content) {
  std::string r;
  r.reserve(content.size() + 9);
  U8(r, op);
  U64(r, content.size());
  r.append(content);
  return r;
}

std::uint32_t Crc32(std::string_view bytes, unsigned long crc = 0) {
  return static_cast<std::uint32_t>(crc32(crc, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

}  // namespace

McapWriter::McapWriter(const std::string& path, const McapOptions& options)
    : path_(path), tmp_path_(path + ".tmp"), options_(options) {
  try {
    file_ = OpenStreamForWriting(tmp_path_);
  } catch (const std::runtime_error& e) {
    throw RenderError(e.what());
  }
  data_crc_ = crc32(0L, Z_NULL, 0);
  Emit(std::string(kMagic, sizeof kMagic));
  std::string header;
  Str(header, options_.profile);
  Str(header, options_.library);
  Emit(Record(kHeader, header));
}

McapWriter::~McapWriter() {
  if (closed_) return;
  if (file_) std::fclose(file_);
  std::error_code ec;
  std::filesystem::remove(tmp_path_, ec);
}

void McapWriter::Fail(const std::string& what) {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  closed_ = true;
  std::error_code ec;
  std::filesystem::remove(tmp_path_, ec);
  throw RenderError(path_ + ": " + what);
}

void McapWriter::Emit(const std::string& bytes) {
  if (!file_) throw RenderError(path_ + ": the file is closed");
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    Fail(std::string("write failed: ") + std::strerror(errno));
  data_crc_ = Crc32(bytes, data_crc_);
  offset_ += bytes.size();
}

std::uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schema_records_.size() + 1);
  std::string c;
  U16(c, id);
  Str(c, name);
  Str(c, encoding);
  Str(c, data);
  schema_records_.push_back(Record(kSchema, c));
  chunk_ += schema_records_.back();
  return id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const std::map<std::string, std::string>& metadata) {
  if (schema_id > schema_records_.size())
    throw RenderError(path_ + ": channel " + topic + ": no schema " + std::to_string(schema_id));
  const auto id = static_cast<std::uint16_t>(channel_records_.size() + 1);
  std::string c;
  U16(c, id);
  U16(c, schema_id);
  Str(c, topic);
  Str(c, message_encoding);
  StringMap(c, metadata);
  channel_records_.push_back(Record(kChannel, c));
  chunk_ += channel_records_.back();
  channel_counts_[id] = 0;
  return id;
}

void McapWriter::Write(std::uint16_t channel_id, std::uint64_t log_time, std::string_view data) {
  Write(channel_id, log_time, log_time, data);
}

void McapWriter::Write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                       std::string_view data) {
  if (channel_id == 0 || channel_id > channel_records_.size())
    throw RenderError(path_ + ": no channel " + std::to_string(channel_id));
  std::string c;
  c.reserve(data.size() + 22);
  U16(c, channel_id);
  U32(c, sequence_[channel_id]++);
  U64(c, log_time);
  U64(c, publish_time);
  c.append(data);
  chunk_messages_[channel_id].emplace_back(log_time, chunk_.size());
  chunk_ += Record(kMessage, c);
  chunk_start_ = chunk_has_messages_ ? std::min(chunk_start_, log_time) : log_time;
  chunk_end_ = chunk_has_messages_ ? std::max(chunk_end_, log_time) : log_time;
  chunk_has_messages_ = true;
  start_time_ = message_count_ ? std::min(start_time_, log_time) : log_time;
  end_time_ = message_count_ ? std::max(end_time_, log_time) : log_time;
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= options_.chunk_size) FlushChunk();
}

void McapWriter::AddMetadata(const std::string& name, const std::map<std::string, std::string>& metadata) {
  std::string c;
  Str(c, name);
  StringMap(c, metadata);
  metadata_records_.push_back({name, Record(kMetadata, c)});  // written after the last chunk (outside chunks)
}

void McapWriter::FlushChunk() {
  if (chunk_.empty()) return;
  std::string compressed;
  std::string compression;
  if (options_.compress) {
    compression = "zstd";
    compressed.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(compressed.data(), compressed.size(), chunk_.data(), chunk_.size(),
                                        options_.zstd_level);
    if (ZSTD_isError(n)) Fail(std::string("zstd: ") + ZSTD_getErrorName(n));
    compressed.resize(n);
  }
  const std::string& records = options_.compress ? compressed : chunk_;
  ChunkIndex index;
  index.start_time = chunk_has_messages_ ? chunk_start_ : 0;
  index.end_time = chunk_has_messages_ ? chunk_end_ : 0;
  index.offset = offset_;
  index.uncompressed_size = chunk_.size();
  index.compressed_size = records.size();
  std::string c;
  U64(c, index.start_time);
  U64(c, index.end_time);
  U64(c, chunk_.size());
  U32(c, Crc32(chunk_));
  Str(c, compression);
  U64(c, records.size());
  c.append(records);
  const std::string chunk = Record(kChunk, c);
  index.length = chunk.size();
  Emit(chunk);

  // One message index per channel in the chunk, by log time (the order of writing among equal times).
  const std::uint64_t indexes_start = offset_;
  for (auto& [channel, entries] : chunk_messages_) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::string m;
    U16(m, channel);
    U32(m, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, at] : entries) U64(m, time), U64(m, at);
    index.message_index_offsets[channel] = offset_;
    Emit(Record(kMessageIndex, m));
  }
  index.message_index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  chunk_.clear();
  chunk_messages_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::Close() {
  if (closed_) return;
  FlushChunk();
  for (const auto& [name, record] : metadata_records_) {
    metadata_indexes_.push_back({offset_, record.size(), name});
    Emit(record);
  }
  {
    std::string c;
    U32(c, static_cast<std::uint32_t>(data_crc_));  // of everything before this record
    Emit(Record(kDataEnd, c));
  }

  // Summary section: groups of records of one opcode each, and where each group is.
  const std::uint64_t summary_start = offset_;
  std::string summary;
  struct Group {
    Op op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Op op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    const std::uint64_t start = summary_start + summary.size();
    for (const std::string& r : records) summary += r;
    groups.push_back({op, start, summary_start + summary.size() - start});
  };
  group(kSchema, schema_records_);
  group(kChannel, channel_records_);
  {
    std::string c;
    U64(c, message_count_);
    U16(c, static_cast<std::uint16_t>(schema_records_.size()));
    U32(c, static_cast<std::uint32_t>(channel_records_.size()));
    U32(c, 0);  // attachments
    U32(c, static_cast<std::uint32_t>(metadata_indexes_.size()));
    U32(c, static_cast<std::uint32_t>(chunk_indexes_.size()));
    U64(c, message_count_ ? start_time_ : 0);
    U64(c, message_count_ ? end_time_ : 0);
    std::string counts;
    for (const auto& [channel, n] : channel_counts_) U16(counts, channel), U64(counts, n);
    Str(c, counts);
    group(kStatistics, {Record(kStatistics, c)});
  }
  {
    std::vector<std::string> records;
    for (const MetadataIndex& m : metadata_indexes_) {
      std::string c;
      U64(c, m.offset);
      U64(c, m.length);
      Str(c, m.name);
      records.push_back(Record(kMetadataIndex, c));
    }
    group(kMetadataIndex, records);
  }
  {
    std::vector<std::string> records;
    for (const ChunkIndex& i : chunk_indexes_) {
      std::string c;
      U64(c, i.start_time);
      U64(c, i.end_time);
      U64(c, i.offset);
      U64(c, i.length);
      std::string offsets;
      for (const auto& [channel, at] : i.message_index_offsets) U16(offsets, channel), U64(offsets, at);
      Str(c, offsets);
      U64(c, i.message_index_length);
      Str(c, options_.compress ? "zstd" : "");
      U64(c, i.compressed_size);
      U64(c, i.uncompressed_size);
      records.push_back(Record(kChunkIndex, c));
    }
    group(kChunkIndex, records);
  }
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const Group& g : groups) {
    std::string c;
    U8(c, g.op);
    U64(c, g.start);
    U64(c, g.length);
    summary += Record(kSummaryOffset, c);
  }
  // Footer: the summary CRC covers the summary, the offsets and the footer up to the CRC itself.
  std::string footer;
  U8(footer, kFooter);
  U64(footer, 8 + 8 + 4);
  U64(footer, summary_start);
  U64(footer, summary_offset_start);
  summary += footer;
  std::string crc;
  U32(crc, Crc32(summary));
  summary += crc;
  summary.append(kMagic, sizeof kMagic);
  Emit(summary);

  if (std::fflush(file_) != 0 || std::ferror(file_)) Fail("write failed");
  if (std::fclose(file_) != 0) {
    file_ = nullptr;
    Fail("write failed");
  }
  file_ = nullptr;
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) Fail("cannot move the finished file into place: " + ec.message());
  closed_ = true;
}

}  // namespace formation::render
