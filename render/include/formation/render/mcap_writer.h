// MCAP files (https://mcap.dev/spec, version 0): the container Foxglove and
// ROS 2 read. Records go into zstd-compressed chunks, each followed by its
// message indexes; closing the file writes the summary section (schemas,
// channels, statistics, metadata and chunk indexes), the summary offsets and
// the footer, with the data-section, chunk and summary CRC32s, so readers
// can seek without scanning the file.
//
//   McapWriter w("run.mcap");
//   const auto s = w.AddSchema("foxglove.PoseInFrame", "jsonschema", schema_text);
//   const auto c = w.AddChannel(s, "/r1/pose", "json");
//   w.Write(c, log_time_ns, json_text);
//   w.Close();  // PATH.tmp renamed to PATH
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace formation::render {

struct McapOptions {
  std::string profile;                    // "" (no well-known profile) or e.g. "ros2"
  std::string library = "formation";      // written into the header
  std::size_t chunk_size = 1 << 20;       // uncompressed bytes after which a chunk is closed
  bool compress = true;                   // zstd; false: chunks are stored uncompressed
  int zstd_level = 3;
};

class McapWriter {
 public:
  // Opens PATH.tmp; throws RenderError naming the file when it cannot.
  explicit McapWriter(const std::string& path, const McapOptions& options = {});
  // Without Close(): the temporary file is removed, PATH is left as it was.
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids start at 1 (schema id 0 means "no schema" in the format).
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata = {});
  // Times in nanoseconds. Throws RenderError for an unknown channel.
  void Write(std::uint16_t channel_id, std::uint64_t log_time, std::string_view data);
  void Write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time, std::string_view data);
  // A Metadata record (written at Close, after the last chunk).
  void AddMetadata(const std::string& name, const std::map<std::string, std::string>& metadata);

  // Writes the last chunk, the summary and the footer, and renames the file
  // into place. Throws RenderError on a write failure (the temporary file is removed).
  void Close();

  std::uint64_t message_count() const { return message_count_; }
  std::uint32_t chunk_count() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct ChunkIndex {
    std::uint64_t start_time = 0, end_time = 0, offset = 0, length = 0;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
    std::uint64_t message_index_length = 0, compressed_size = 0, uncompressed_size = 0;
  };
  struct MetadataIndex {
    std::uint64_t offset = 0, length = 0;
    std::string name;
  };
  void FlushChunk();
  void Emit(const std::string& bytes);  // to the file, through the data-section CRC
  void Fail(const std::string& what);

  std::string path_, tmp_path_;
  McapOptions options_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;       // bytes written so far
  unsigned long data_crc_ = 0;     // CRC32 of the data section so far
  bool closed_ = false;

  std::vector<std::string> schema_records_, channel_records_;  // as written, for the summary
  std::map<std::uint16_t, std::uint32_t> sequence_;            // per channel
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0, start_time_ = 0, end_time_ = 0;

  std::string chunk_;  // uncompressed records of the open chunk
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_messages_;  // (time, offset)
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<std::pair<std::string, std::string>> metadata_records_;  // (name, record) until Close
  std::vector<MetadataIndex> metadata_indexes_;
};

}  // namespace formation::render
