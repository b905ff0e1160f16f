// Fuzz targets for the parsers of untrusted input. Each target file defines
// LLVMFuzzerTestOneInput; it is built either as a libFuzzer program (clang, preset
// "fuzz") or linked with driver.cpp, which replays the seed corpus and a fixed number of
// seeded random mutations of it, so every ctest run (and the ASan one) fuzzes a little.
#pragma once

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
