#pragma once
// What a fuzz target may see: InputError is the answer to bad input (exit 2 in
// the CLI); anything else escaping the scene code is a finding, so it aborts
// with the message, and libFuzzer saves the input.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "host/common/error.h"

namespace fracvol::fuzz {

template <class F>
void expectOnlyInputErrors(F&& f) {
    try {
        f();
    } catch (const InputError&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz finding: an exception other than InputError: %s\n", e.what());
        std::abort();
    }
}

}  // namespace fracvol::fuzz
