// A single-producer single-consumer byte ring of length-prefixed records, preallocated: the
// receive path hands records to the log writer thread without allocating or blocking (a full
// ring refuses the record and the caller counts the drop).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <vector>

namespace tumble::rigd {

class SpscRing {
  public:
    // capacity_bytes is rounded up to a power of two.
    explicit SpscRing(size_t capacity_bytes) {
        size_t c = 1;
        while (c < capacity_bytes) c <<= 1;
        // Default-initialised: pages are touched (and count in RSS) only as the ring fills.
        buf_.reset(new uint8_t[c]);
        size_ = c;
        mask_ = c - 1;
    }

    // Producer: one record of up to two parts (header + body) copied in. False when full.
    bool push(std::span<const uint8_t> a, std::span<const uint8_t> b = {}) {
        const uint32_t len = static_cast<uint32_t>(a.size() + b.size());
        const size_t need = sizeof len + len;
        const uint64_t head = head_.load(std::memory_order_relaxed);
        const uint64_t tail = tail_.load(std::memory_order_acquire);
        if (need > size_ - (head - tail)) return false;
        copy_in(head, &len, sizeof len);
        copy_in(head + sizeof len, a.data(), a.size());
        copy_in(head + sizeof len + a.size(), b.data(), b.size());
        head_.store(head + need, std::memory_order_release);
        return true;
    }

    // Consumer: copies the next record into `out` (resized; the consumer thread may
    // allocate). False when empty.
    bool pop(std::vector<uint8_t>& out) {
        const uint64_t tail = tail_.load(std::memory_order_relaxed);
        const uint64_t head = head_.load(std::memory_order_acquire);
        if (head == tail) return false;
        uint32_t len = 0;
        copy_out(tail, &len, sizeof len);
        out.resize(len);
        copy_out(tail + sizeof len, out.data(), len);
        tail_.store(tail + sizeof len + len, std::memory_order_release);
        return true;
    }

    size_t used_bytes() const {
        return static_cast<size_t>(head_.load(std::memory_order_acquire) -
                                   tail_.load(std::memory_order_acquire));
    }
    size_t capacity() const { return size_; }

  private:
    void copy_in(uint64_t at, const void* src, size_t n) {
        const auto* s = static_cast<const uint8_t*>(src);
        while (n > 0) {
            const size_t off = static_cast<size_t>(at & mask_);
            const size_t k = std::min(n, size_ - off);
            std::memcpy(buf_.get() + off, s, k);
            s += k;
            at += k;
            n -= k;
        }
    }
    void copy_out(uint64_t at, void* dst, size_t n) const {
        auto* d = static_cast<uint8_t*>(dst);
        while (n > 0) {
            const size_t off = static_cast<size_t>(at & mask_);
            const size_t k = std::min(n, size_ - off);
            std::memcpy(d, buf_.get() + off, k);
            d += k;
            at += k;
            n -= k;
        }
    }

    std::unique_ptr<uint8_t[]> buf_;
    size_t size_ = 0;
    size_t mask_ = 0;
    alignas(64) std::atomic<uint64_t> head_{0};
    alignas(64) std::atomic<uint64_t> tail_{0};
};

}  // namespace tumble::rigd
