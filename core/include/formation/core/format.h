// Numbers in messages: the shortest text that reads back to the same value.
#pragma once

#include <charconv>
#include <string>

namespace formation {

inline std::string FormatNumber(double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc() ? std::string(buffer, end) : std::string("?");
}

}  // namespace formation
