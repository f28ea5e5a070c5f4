#pragma once
// This machine's physical memory, for the checks that refuse what cannot be held.
#include <unistd.h>

#include <cstdint>

namespace fracvol {

inline std::uint64_t hostMemoryBytes() {
    return std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGE_SIZE));
}

}  // namespace fracvol
