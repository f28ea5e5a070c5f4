#pragma once
// The two kinds of failure the command line distinguishes (exit codes 2 and 1).
// Both carry a complete, human-readable message naming the culprit.
#include <stdexcept>
#include <string>

namespace fracvol {

// Bad usage or bad input: a malformed scene, an absurd size, an unwritable
// output path. main() exits with code 2.
class InputError : public std::runtime_error {
public:
    explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// The input was fine but the machine could not do it: no OpenCL device, out of
// memory, a kernel that failed to build. main() exits with code 1.
class RuntimeError : public std::runtime_error {
public:
    explicit RuntimeError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace fracvol
