// Figure geometry: points and axis-aligned rectangles in pixel coordinates
// (origin at the top-left corner of the figure, x to the right, y down; pixel
// (i, j) covers [i, i+1) x [j, j+1)).
#pragma once

#include <algorithm>

namespace slgp::render {

struct Point {
  float x = 0, y = 0;
  friend constexpr bool operator==(const Point&, const Point&) = default;
};

constexpr Point operator+(Point a, Point b) { return {a.x + b.x, a.y + b.y}; }
constexpr Point operator-(Point a, Point b) { return {a.x - b.x, a.y - b.y}; }
constexpr Point operator*(Point a, float s) { return {a.x * s, a.y * s}; }

struct Rect {
  float x = 0, y = 0, width = 0, height = 0;

  friend constexpr bool operator==(const Rect&, const Rect&) = default;
  constexpr float left() const { return x; }
  constexpr float right() const { return x + width; }
  constexpr float top() const { return y; }
  constexpr float bottom() const { return y + height; }
  constexpr Point center() const { return {x + width / 2, y + height / 2}; }
  static constexpr Rect from_corners(float x0, float y0, float x1, float y1) {
    return {std::min(x0, x1), std::min(y0, y1), std::max(x0, x1) - std::min(x0, x1),
            std::max(y0, y1) - std::min(y0, y1)};
  }
  // The rectangle shrunk by `left`, `top`, `right`, `bottom` pixels.
  constexpr Rect inset(float left, float top, float right, float bottom) const {
    return {x + left, y + top, std::max(0.0f, width - left - right), std::max(0.0f, height - top - bottom)};
  }
  constexpr Rect inset(float all) const { return inset(all, all, all, all); }
  constexpr bool contains(Point p) const { return p.x >= x && p.x <= right() && p.y >= y && p.y <= bottom(); }
  // True when `other` lies inside this rectangle (within `slack` pixels).
  constexpr bool contains(const Rect& other, float slack = 0) const {
    return other.x >= x - slack && other.y >= y - slack && other.right() <= right() + slack &&
           other.bottom() <= bottom() + slack;
  }
  // True when the interiors overlap (touching edges do not count).
  constexpr bool overlaps(const Rect& other) const {
    return x < other.right() && other.x < right() && y < other.bottom() && other.y < bottom();
  }
  constexpr Rect united(const Rect& other) const {
    return from_corners(std::min(x, other.x), std::min(y, other.y), std::max(right(), other.right()),
                        std::max(bottom(), other.bottom()));
  }
};

}  // namespace slgp::render
