#include <gtest/gtest.h>

#include "model/document.h"

using namespace um;

namespace {
Contour contour(const std::string& name, bool closed, std::vector<Vec2> points) {
  Contour c;
  c.name = name;
  c.closed = closed;
  c.points = std::move(points);
  return c;
}

Series two_objects() {
  Series s;
  Section a;
  a.index = 1;
  a.contours.push_back(contour("axon", true, {{0, 0}, {1, 0}, {1, 1}}));
  a.contours.push_back(contour("dend", true, {{2, 0}, {3, 0}, {3, 1}}));
  a.contours.push_back(contour("axon", false, {{0, 0}, {5, 5}}));
  s.sections.push_back(a);
  return s;
}
}  // namespace

TEST(Document, ObjectsCollectedByName) {
  Document d;
  d.reset(two_objects());
  ASSERT_EQ(d.state().objects.size(), 2u);
  const Object& axon = *d.state().objects.at(1);
  EXPECT_EQ(axon.name, "axon");
  EXPECT_EQ(axon.contours.size(), 1u);
  EXPECT_EQ(axon.open_traces.size(), 1u);
}

TEST(Document, UndoRedoSwapImmutableVersions) {
  Document d;
  d.reset(two_objects());
  std::uint32_t seen = 0;
  d.add_listener([&](std::uint32_t m) { seen |= m; });
  auto before = d.snapshot();
  DocumentState next = d.state();
  auto renamed = std::make_shared<Object>(*next.objects.at(1));
  renamed->name = "axon-1";
  next.objects[1] = renamed;
  d.commit(next, kChangeObjects, "rename axon");
  EXPECT_EQ(d.state().objects.at(1)->name, "axon-1");
  EXPECT_EQ(before->objects.at(1)->name, "axon");  // a snapshot never changes
  EXPECT_EQ(d.state().objects.at(2), before->objects.at(2));  // unchanged objects are shared
  EXPECT_TRUE(d.can_undo());
  EXPECT_EQ(d.undo_text(), "rename axon");
  d.undo();
  EXPECT_EQ(d.state().objects.at(1)->name, "axon");
  EXPECT_TRUE(d.can_redo());
  d.redo();
  EXPECT_EQ(d.state().objects.at(1)->name, "axon-1");
  EXPECT_EQ(seen & kChangeObjects, kChangeObjects);
  // A new edit after undo drops the redo branch.
  d.undo();
  d.commit(d.state(), kChangeObjects, "noop");
  EXPECT_FALSE(d.can_redo());
}

TEST(SurfaceMesh, AreaVolumeAndProperties) {
  SurfaceMesh m;
  auto v0 = m.add_vertex({0, 0, 0}), v1 = m.add_vertex({1, 0, 0}), v2 = m.add_vertex({0, 1, 0}),
       v3 = m.add_vertex({0, 0, 1});
  m.add_triangle(v0, v2, v1);
  m.add_triangle(v0, v1, v3);
  m.add_triangle(v0, v3, v2);
  m.add_triangle(v1, v2, v3);
  EXPECT_NEAR(m.signed_volume(), 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(m.area(), 1.5 + std::sqrt(3.0) / 2.0, 1e-14);
  auto& region = m.face_properties().add<int>("f:region", -1);
  EXPECT_EQ(region.size(), 4u);
  EXPECT_EQ(region[3], -1);
  m.add_vertex({2, 2, 2});
  EXPECT_THROW(m.face_properties().get<double>("f:region"), std::invalid_argument);
  EXPECT_THROW(m.add_triangle(0, 0, 1), std::invalid_argument);
  SurfaceMesh copy = m;
  copy.face_properties().get<int>("f:region")[0] = 7;
  EXPECT_EQ(m.face_properties().get<int>("f:region")[0], -1);
}
