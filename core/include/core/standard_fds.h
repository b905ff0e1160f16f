// Descriptors 0, 1 and 2 kept open: a program started with one of them closed (`2>&-`)
// would hand that number to the first file it opens, and what it prints to stdout or
// stderr would land in that file (log lines inside a track CSV).
#pragma once

namespace am {

// Opens /dev/null on each of descriptors 0-2 that is closed. Call first in main(), before
// any file is opened. False when /dev/null cannot be opened.
bool openStandardDescriptors();

}  // namespace am
