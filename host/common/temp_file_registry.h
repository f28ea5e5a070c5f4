#pragma once
// Temporaries that must not outlive the process: removed by a handler for
// SIGINT, SIGTERM and SIGHUP (installed at registration, only where the
// signal's action is the default, so `nohup` keeps ignoring SIGHUP), which
// then lets the signal end the process as it would have. And temporaries that
// did outlive theirs (after SIGKILL or a crash): found by name and removed.
#include <filesystem>
#include <string>

namespace fracvol {

// The handle of a registered temporary; unregister it once renamed or removed.
// -1 when the table is full (the temporary is then only cleaned by a later run).
int registerTempFile(const std::filesystem::path& tmp);
void unregisterTempFile(int handle);

// Removes, in `dir`, the temporaries named `prefix` + PID + "-" + N whose process
// no longer exists (kill(PID, 0) fails with ESRCH). Errors are ignored: this is
// tidying, never a reason to fail a write.
void removeTempFilesOfDeadProcesses(const std::filesystem::path& dir, const std::string& prefix);

}  // namespace fracvol
