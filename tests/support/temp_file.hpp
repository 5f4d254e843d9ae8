// A file of the test's own under /tmp: made empty by mkstemp, removed when the test is done with it,
// so a log or record path never collides between suites running at once.
#pragma once

#include <cstdlib>
#include <cstring>
#include <unistd.h>

namespace teleop::test {

class TempFile {
public:
    // stem: a name prefix such as "test_can_log"; the file is /tmp/<stem>_XXXXXX.
    explicit TempFile(const char* stem) {
        std::strncpy(path_, "/tmp/", sizeof path_ - 1);
        std::strncat(path_, stem, sizeof path_ - 13);
        std::strncat(path_, "_XXXXXX", sizeof path_ - std::strlen(path_) - 1);
        fd_ = ::mkstemp(path_);
        ok_ = fd_ >= 0;
    }
    ~TempFile() {
        if (fd_ >= 0) ::close(fd_);
        if (ok_) ::unlink(path_);
    }
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;

    bool ok() const { return ok_; }
    const char* path() const { return path_; }
    // The open descriptor, handed over: the caller closes it (a LogWriter owns it).
    int release_fd() { const int fd = fd_; fd_ = -1; return fd; }

private:
    char path_[128] = "";
    int fd_ = -1;
    bool ok_ = false;
};

}  // namespace teleop::test
