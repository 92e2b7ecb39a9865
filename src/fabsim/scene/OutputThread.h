/// @brief One background thread that writes a frame's files while the next frame simulates.
///
/// Jobs run in submission order, one at a time, and at most one waits for the thread: `submit`
/// first waits for the job before (so memory is bounded by two frames' snapshots, the one being
/// written and the one being filled). A job's exception is kept and rethrown on the caller's
/// thread by the next `submit` or `wait`. Disabled (output.write_in_background false), `submit`
/// runs the job at once on the caller's thread, which is the synchronous behaviour.
#pragma once

#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace fabsim::scene {

class OutputThread {
public:
    explicit OutputThread(bool background)
    {
        if (background) mThread = std::thread([this] { serve(); });
    }
    OutputThread(const OutputThread&) = delete;
    OutputThread& operator=(const OutputThread&) = delete;

    /// Lets the job in flight finish (a frame being written is completed, also when the caller
    /// is unwinding from an error or an abort), then ends the thread. Its error is dropped: the
    /// caller is already leaving with one, or has called `wait`.
    ~OutputThread()
    {
        if (!mThread.joinable()) return;
        {
            std::unique_lock lock(mMutex);
            mIdle.wait(lock, [this] { return !mJob; });
            mQuit = true;
        }
        mWork.notify_one();
        mThread.join();
    }

    /// Waits for the previous job (rethrowing its error), then hands `job` to the thread.
    void submit(std::function<void()> job)
    {
        if (!mThread.joinable()) {
            job();
            return;
        }
        wait();
        {
            std::lock_guard lock(mMutex);
            mJob = std::move(job);
        }
        mWork.notify_one();
    }

    /// Waits until no job is in flight; rethrows the error of the last one, if it failed.
    void wait()
    {
        const auto start = std::chrono::steady_clock::now();
        std::exception_ptr error;
        {
            std::unique_lock lock(mMutex);
            mIdle.wait(lock, [this] { return !mJob; });
            std::swap(error, mError);
        }
        mWaitedSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (error) std::rethrow_exception(error);
    }

    /// Time the caller has spent in `wait` (and so in `submit`) waiting for the thread.
    double waitedSeconds() const { return mWaitedSeconds; }

private:
    void serve()
    {
        std::unique_lock lock(mMutex);
        for (;;) {
            mWork.wait(lock, [this] { return mJob || mQuit; });
            if (!mJob) return; // quit, nothing in flight
            lock.unlock();
            std::exception_ptr error;
            try {
                mJob();
            } catch (...) {
                error = std::current_exception();
            }
            lock.lock();
            mError = error;
            mJob = nullptr;
            mIdle.notify_all();
        }
    }

    std::thread mThread;
    std::mutex mMutex;
    std::condition_variable mWork, mIdle;
    std::function<void()> mJob; ///< the job in flight (set until it has run)
    std::exception_ptr mError;
    bool mQuit = false;
    double mWaitedSeconds = 0.0;
};

} // namespace fabsim::scene
