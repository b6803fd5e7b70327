// The shortest text that reads back to the same double, character for
// character what std::to_chars(first, last, value) writes (its plain form:
// %f or %e style, whichever is shorter, %f on a tie; the digits closest to
// the value among the shortest, ties to even), in a fraction of its time.
// The digits come from Schubfach (R. Giulietti, "The Schubfach way to render
// doubles", 2020) with exact products, for zero and |value| in
// [2^-70, 2^53), where the log's numbers are; other values go to
// std::to_chars.
#pragma once

namespace formation::internal {

// Writes the text (at most 24 characters) at `first` and returns its end;
// `first` must have room for kShortestBufferSize bytes (the bytes past the
// end are scratch).
inline constexpr int kShortestBufferSize = 48;
char* WriteShortest(char* first, double value);

}  // namespace formation::internal
