// Binary frame channel of porousIcoFoam's coupled mode (frame layout: FRAMES.md).
//
// Two named pipes: the solver writes MESH and OUTPUT frames to `output` and reads INPUT and END
// frames from `input`. Opening order (both sides must follow it, or they deadlock): the solver
// opens `output` for writing first (this blocks until the driver opens it for reading), writes
// the MESH frame, then opens `input` for reading.
//
// Every failure (closed pipe, short read, bad magic, inconsistent frame) prints one line starting
// with "porousIcoFoam: coupling error:" on stderr and exits with a non-zero code:
//     2  pipe closed, short read or write, I/O error
//     3  malformed frame (bad magic, wrong cell count, invalid number)

#ifndef porousIcoFoam_fifoChannel_H
#define porousIcoFoam_fifoChannel_H

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <poll.h>
#include <sched.h>
#include <unistd.h>

static_assert
(
    __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
    "coupling frames are little-endian and are copied without conversion"
);
static_assert(sizeof(double) == 8, "frames carry IEEE 754 binary64 numbers");

namespace porousCoupling
{

constexpr std::uint32_t magicMesh = 0x4853454D;    // "MESH"
constexpr std::uint32_t magicInput = 0x54555049;   // "IPUT"
constexpr std::uint32_t magicOutput = 0x5054554F;  // "OUTP"
constexpr std::uint32_t magicEnd = 0x21444E45;     // "END!"
constexpr std::uint32_t magicSave = 0x45564153;    // "SAVE"
constexpr std::uint32_t magicSnapshot = 0x50414E53;  // "SNAP"
constexpr std::uint32_t magicLoad = 0x44414F4C;    // "LOAD"

constexpr int exitPipe = 2;
constexpr int exitFrame = 3;

//- Called by fail() with the exit code before it exits (a parallel run sets it to end every
//  rank: UPstream::exit, i.e. MPI_Abort with the code).
inline std::function<void(int)>& failExitHook()
{
    static std::function<void(int)> hook;
    return hook;
}

[[noreturn]] inline void fail(const std::string& msg, int code)
{
    std::cout.flush();
    std::cerr << "porousIcoFoam: coupling error: " << msg << std::endl;
    if (failExitHook()) failExitHook()(code);
    std::exit(code);
}

inline std::string hex32(std::uint32_t v)
{
    char buf[16];
    std::snprintf(buf, sizeof(buf), "0x%08X", v);
    return buf;
}

class FifoChannel
{
    int inFd_ = -1;
    double spinWait_ = 0;
    std::chrono::steady_clock::time_point spinSuspendedUntil_{};
    std::chrono::steady_clock::time_point strikeWindow_{};
    int strikes_ = 0;
    int outFd_ = -1;
    std::string inPath_;
    std::string outPath_;
    std::vector<char> out_;

    static int openFifo(const std::string& path, int flags, const char* role)
    {
        struct stat st;
        if (::stat(path.c_str(), &st) != 0)
        {
            fail(std::string(role) + " " + path + ": " + std::strerror(errno), exitPipe);
        }
        if (!S_ISFIFO(st.st_mode))
        {
            fail(std::string(role) + " " + path + " is not a FIFO", exitPipe);
        }
        int fd;
        do
        {
            fd = ::open(path.c_str(), flags);
        } while (fd < 0 && errno == EINTR);
        if (fd < 0)
        {
            fail
            (
                std::string("cannot open ") + role + " " + path + ": "
              + std::strerror(errno),
                exitPipe
            );
        }
        return fd;
    }

public:

    FifoChannel() = default;
    FifoChannel(const FifoChannel&) = delete;
    FifoChannel& operator=(const FifoChannel&) = delete;

    ~FifoChannel()
    {
        if (inFd_ >= 0) ::close(inFd_);
        if (outFd_ >= 0) ::close(outFd_);
    }

    //- Open the output pipe (blocks until the driver opens it for reading).
    void openOutput(const std::string& path)
    {
        // A reader that went away must give EPIPE (and a message), not kill us silently.
        std::signal(SIGPIPE, SIG_IGN);
        outPath_ = path;
        outFd_ = openFifo(path, O_WRONLY, "output pipe");
    }

    //- Open the input pipe (blocks until the driver opens it for writing).
    void openInput(const std::string& path)
    {
        inPath_ = path;
        inFd_ = openFifo(path, O_RDONLY, "input pipe");
    }

    //- Poll the input pipe for the next frame before the blocking read of readMagic:
    //  `seconds` of polling, yielding the CPU between polls (0: block at once). An engine
    //  that sleeps between its turns restarts cold and is woken on an idle core; one that
    //  polls on its own core answers within a microsecond (yadefoam's backends/placement.rs).
    //  Polling stops as soon as a yield kept us off the CPU for more than 1 ms (another
    //  process wants the core: a yielding poller would then wait a whole time slice of it
    //  for the CPU); after three such yields within 0.1 s it is suspended for the next
    //  second (the driver's rule, yadefoam's process.rs).
    void setSpinWait(double seconds)
    {
        spinWait_ = seconds > 0 ? seconds : 0;
    }

    void spinUntilReadable()
    {
        using clock = std::chrono::steady_clock;
        if (spinWait_ <= 0 || clock::now() < spinSuspendedUntil_) return;
        const auto until = clock::now() + std::chrono::duration<double>(spinWait_);
        while (true)
        {
            pollfd pfd{inFd_, POLLIN, 0};
            if (::poll(&pfd, 1, 0) > 0) return;      // data, or the writer closed
            const auto before = clock::now();
            if (before >= until) return;
            sched_yield();
            const auto after = clock::now();
            if (after - before > std::chrono::milliseconds(1))
            {
                if (after - strikeWindow_ > std::chrono::milliseconds(100))
                {
                    strikeWindow_ = after;
                    strikes_ = 0;
                }
                if (++strikes_ >= 3)
                {
                    strikes_ = 0;
                    spinSuspendedUntil_ = after + std::chrono::seconds(1);
                }
                return;
            }
        }
    }

    //- Read exactly n bytes; `what` names the item for the error message.
    //  Returns false only when atFrameStart and the pipe is closed before the first byte.
    bool readExact(void* dst, std::size_t n, const char* what, bool atFrameStart = false)
    {
        char* p = static_cast<char*>(dst);
        std::size_t got = 0;
        while (got < n)
        {
            const ssize_t r = ::read(inFd_, p + got, n - got);
            if (r < 0)
            {
                if (errno == EINTR) continue;
                fail
                (
                    std::string("read error on ") + inPath_ + " (" + what + "): "
                  + std::strerror(errno),
                    exitPipe
                );
            }
            if (r == 0)
            {
                if (atFrameStart && got == 0) return false;
                fail
                (
                    "short read on " + inPath_ + ": pipe closed after "
                  + std::to_string(got) + " of " + std::to_string(n) + " bytes of "
                  + what,
                    exitPipe
                );
            }
            got += std::size_t(r);
        }
        return true;
    }

    template<class T>
    T read(const char* what)
    {
        T v;
        readExact(&v, sizeof(T), what);
        return v;
    }

    //- Magic number of the next frame; a pipe closed between frames is an error
    //  (the driver must send END).
    std::uint32_t readMagic()
    {
        spinUntilReadable();
        std::uint32_t m;
        if (!readExact(&m, sizeof(m), "frame magic", true))
        {
            fail
            (
                "input pipe " + inPath_ + " closed without an END frame",
                exitPipe
            );
        }
        return m;
    }

    // Output frames are assembled in a buffer and written with one call sequence.
    void begin(std::uint32_t magic)
    {
        out_.clear();
        put(magic);
    }

    template<class T>
    void put(const T& v)
    {
        const char* p = reinterpret_cast<const char*>(&v);
        out_.insert(out_.end(), p, p + sizeof(T));
    }

    void putBytes(const void* src, std::size_t n)
    {
        const char* p = static_cast<const char*>(src);
        out_.insert(out_.end(), p, p + n);
    }

    void flush()
    {
        std::size_t done = 0;
        while (done < out_.size())
        {
            const ssize_t w = ::write(outFd_, out_.data() + done, out_.size() - done);
            if (w < 0)
            {
                if (errno == EINTR) continue;
                fail
                (
                    std::string("write error on ") + outPath_ + ": "
                  + (errno == EPIPE ? "pipe closed by the reader" : std::strerror(errno)),
                    exitPipe
                );
            }
            done += std::size_t(w);
        }
        out_.clear();
    }
};

} // namespace porousCoupling

#endif
