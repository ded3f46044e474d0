#pragma once
// Internal to libdesign: a thread-safe map of immutable tables built on first use, with a cap on
// their total size, for the per-value data that many points of an RC sweep share (T on the
// counting circle per M0 in rc_analysis.cpp, the small-gain factors per cutoff and per m2 in
// rc_sweep.cpp). A table depends only on its key, so which thread builds it does not matter:
// the results are the same for every thread count.
#include <map>
#include <memory>
#include <mutex>

namespace spm::design::detail {

template <class Key, class Table>
class LazyTableMap {
 public:
  /// max_size: cap on the sum of the sizes of the stored tables.
  explicit LazyTableMap(long max_size) : max_size_(max_size) {}

  /// The table of key: build() (returning a Table) on first use, under the lock, when the total
  /// size stays within the cap; nullptr once it would not (the caller computes directly).
  /// size: the table's size in the cap's unit, known before it is built.
  template <class Build>
  std::shared_ptr<const Table> Get(const Key& key, long size, Build&& build) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = tables_.find(key);
    if (it != tables_.end()) return it->second;
    if (total_ + size > max_size_) return nullptr;
    auto table = std::make_shared<const Table>(build());
    total_ += size;
    tables_.emplace(key, table);
    return table;
  }

  /// Sum of the sizes of the stored tables.
  long TotalSize() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return total_;
  }

 private:
  const long max_size_;
  mutable std::mutex mutex_;
  std::map<Key, std::shared_ptr<const Table>> tables_;
  long total_ = 0;
};

}  // namespace spm::design::detail
