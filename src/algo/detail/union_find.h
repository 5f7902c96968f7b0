#pragma once
// Internal to um_algo: disjoint sets over 0..n-1 whose unions put the smaller root on top, so
// the roots (and whatever is numbered or ordered by them) do not depend on the order of the
// unions: the weld of the repair, the components of the certificate and of the ECS pieces.
#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

namespace um::detail {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n = 0) : p_(n) { std::iota(p_.begin(), p_.end(), std::size_t{0}); }
  /// A new singleton set; its label is returned (one more than the last).
  std::size_t add() {
    p_.push_back(p_.size());
    return p_.size() - 1;
  }
  std::size_t find(std::size_t x) {
    while (p_[x] != x) x = p_[x] = p_[p_[x]];
    return x;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a != b) p_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::size_t> p_;
};

}  // namespace um::detail
