/// @file LendingPool.h
/// @brief Internal: scratch objects lent to the tasks that run at once, so
///        that a stage keeps one per task in flight rather than one per item
///        of work (the level-set fronts' leaf lists, the boundary cut's flow
///        graphs).
#pragma once

#include <memory>
#include <mutex>
#include <utility>
#include <vector>

namespace vdbseg::detail {

/// @brief A free list of objects of type T. Which object a task gets must
///        not change any result: a task writes every value of its object
///        before it reads it, and an object goes back clean even when the
///        task throws.
template <typename T>
class LendingPool
{
public:
    /// An object on loan; given back to the pool when the lease ends.
    class Lease
    {
    public:
        Lease(LendingPool& pool, std::unique_ptr<T> object) : mPool(pool), mObject(std::move(object)) {}
        ~Lease() { mPool.giveBack(std::move(mObject)); }
        Lease(const Lease&) = delete;
        Lease& operator=(const Lease&) = delete;
        T& operator*() const { return *mObject; }
        T* operator->() const { return mObject.get(); }

    private:
        LendingPool& mPool;
        std::unique_ptr<T> mObject;
    };

    /// @brief A free object, or make() (returning std::unique_ptr<T>) when
    ///        every one is on loan. Thread-safe.
    template <typename Make>
    [[nodiscard]] Lease lend(const Make& make)
    {
        std::unique_ptr<T> object;
        {
            const std::lock_guard<std::mutex> lock(mMutex);
            if (!mFree.empty()) {
                object = std::move(mFree.back());
                mFree.pop_back();
            }
        }
        if (!object) object = make();
        return Lease(*this, std::move(object));
    }

private:
    void giveBack(std::unique_ptr<T> object)
    {
        const std::lock_guard<std::mutex> lock(mMutex);
        mFree.push_back(std::move(object));
    }

    std::mutex mMutex;
    std::vector<std::unique_ptr<T>> mFree;
};

} // namespace vdbseg::detail
