#pragma once
// A triangle surface as flat arrays with named, typed per-vertex and per-face property
// arrays (modelled on pmp-library's SurfaceMesh, without halfedge connectivity: algorithms
// that need connectivity build it, or convert to CGAL inside their .cpp).
//
// Units are the series units. Triangles are counter-clockwise seen from outside.
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <vector>

#include "core/geometry.h"

namespace um {

class BasePropertyArray {
 public:
  virtual ~BasePropertyArray() = default;
  virtual void resize(std::size_t n) = 0;
  virtual std::unique_ptr<BasePropertyArray> clone() const = 0;
  virtual const std::type_info& type() const = 0;
};

template <class T>
class PropertyArray final : public BasePropertyArray {
 public:
  std::vector<T> data;
  T default_value{};
  void resize(std::size_t n) override { data.resize(n, default_value); }
  std::unique_ptr<BasePropertyArray> clone() const override {
    return std::make_unique<PropertyArray<T>>(*this);
  }
  const std::type_info& type() const override { return typeid(T); }
};

/// Named property arrays kept the same length as the elements they describe.
class PropertyStore {
 public:
  PropertyStore() = default;
  PropertyStore(const PropertyStore& o) { *this = o; }
  PropertyStore& operator=(const PropertyStore& o) {
    if (this == &o) return *this;
    arrays_.clear();
    size_ = o.size_;
    for (const auto& [k, v] : o.arrays_) arrays_[k] = v->clone();
    return *this;
  }
  PropertyStore(PropertyStore&&) = default;
  PropertyStore& operator=(PropertyStore&&) = default;

  template <class T>
  std::vector<T>& add(const std::string& name, T default_value = T{}) {
    auto it = arrays_.find(name);
    if (it != arrays_.end()) return get<T>(name);
    auto arr = std::make_unique<PropertyArray<T>>();
    arr->default_value = default_value;
    arr->resize(size_);
    auto& ref = arr->data;
    arrays_[name] = std::move(arr);
    return ref;
  }
  template <class T>
  std::vector<T>& get(const std::string& name) {
    return typed<T>(name).data;
  }
  template <class T>
  const std::vector<T>& get(const std::string& name) const {
    return const_cast<PropertyStore*>(this)->typed<T>(name).data;
  }
  bool has(const std::string& name) const { return arrays_.count(name) != 0; }
  void remove(const std::string& name) { arrays_.erase(name); }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& kv : arrays_) n.push_back(kv.first);
    return n;
  }
  void resize(std::size_t n) {
    size_ = n;
    for (auto& kv : arrays_) kv.second->resize(n);
  }

 private:
  template <class T>
  PropertyArray<T>& typed(const std::string& name) {
    auto it = arrays_.find(name);
    if (it == arrays_.end()) throw std::out_of_range("no property array '" + name + "'");
    auto* p = dynamic_cast<PropertyArray<T>*>(it->second.get());
    if (!p) throw std::invalid_argument("property array '" + name + "' has another type");
    return *p;
  }
  std::map<std::string, std::unique_ptr<BasePropertyArray>> arrays_;
  std::size_t size_ = 0;
};

class SurfaceMesh {
 public:
  using Triangle = std::array<std::uint32_t, 3>;

  std::uint32_t add_vertex(Vec3 p) {
    positions_.push_back(p);
    vprops_.resize(positions_.size());
    return static_cast<std::uint32_t>(positions_.size() - 1);
  }
  /// Precondition: the three indices are existing, distinct vertices.
  std::uint32_t add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    if (a >= positions_.size() || b >= positions_.size() || c >= positions_.size() || a == b ||
        b == c || a == c)
      throw std::invalid_argument("add_triangle: invalid vertex indices");
    triangles_.push_back({a, b, c});
    fprops_.resize(triangles_.size());
    return static_cast<std::uint32_t>(triangles_.size() - 1);
  }
  /// Appends triangles in bulk (the same precondition and check as add_triangle, one property
  /// resize for all): for generators that make millions.
  void add_triangles(const Triangle* first, const Triangle* last) {
    const std::size_t nv = positions_.size();
    for (const Triangle* t = first; t != last; ++t)
      if ((*t)[0] >= nv || (*t)[1] >= nv || (*t)[2] >= nv || (*t)[0] == (*t)[1] || (*t)[1] == (*t)[2] ||
          (*t)[0] == (*t)[2])
        throw std::invalid_argument("add_triangles: invalid vertex indices");
    triangles_.insert(triangles_.end(), first, last);
    fprops_.resize(triangles_.size());
  }
  void reserve(std::size_t vertices, std::size_t triangles) {
    positions_.reserve(vertices);
    triangles_.reserve(triangles);
  }
  std::size_t num_vertices() const { return positions_.size(); }
  std::size_t num_triangles() const { return triangles_.size(); }
  const std::vector<Vec3>& positions() const { return positions_; }
  std::vector<Vec3>& positions() { return positions_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }

  PropertyStore& vertex_properties() { return vprops_; }
  const PropertyStore& vertex_properties() const { return vprops_; }
  PropertyStore& face_properties() { return fprops_; }
  const PropertyStore& face_properties() const { return fprops_; }

  Box3 bounding_box() const {
    Box3 b;
    for (const Vec3& p : positions_) b.extend(p);
    return b;
  }
  /// Sum of triangle areas (series units squared).
  double area() const;
  /// Signed enclosed volume by the divergence theorem; positive for outward orientation.
  double signed_volume() const;

 private:
  std::vector<Vec3> positions_;
  std::vector<Triangle> triangles_;
  PropertyStore vprops_, fprops_;
};

}  // namespace um
