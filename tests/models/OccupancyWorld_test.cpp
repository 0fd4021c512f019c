#include "models/OccupancyWorld.h"

#include <gtest/gtest.h>

#include <cmath>

using dpslam::models::OccupancyWorld;

TEST(OccupancyWorld, RectangleCoversExactlyItsCells) {
  OccupancyWorld w = OccupancyWorld::empty(0.1, 0, 0, 50, 50);
  w.fillRectangle(1.0, 1.0, 2.0, 1.5);  // ends on cell boundaries
  EXPECT_EQ(w.occupiedCount(), 10u * 5u);
  EXPECT_TRUE(w.occupiedAt(1.05, 1.05));
  EXPECT_TRUE(w.occupiedAt(1.95, 1.45));
  EXPECT_FALSE(w.occupiedAt(2.05, 1.2));
  EXPECT_FALSE(w.occupiedAt(1.5, 1.55));
  EXPECT_FALSE(w.occupiedAt(-1, -1));  // outside: free
}

TEST(OccupancyWorld, RayStopsAtTheFirstOccupiedCellBoundary) {
  OccupancyWorld w = OccupancyWorld::empty(0.05, -1, -1, 200, 200);
  w.fillRectangle(3.0, -1, 3.1, 9);  // wall at x = 3
  EXPECT_NEAR(w.castRay(1.0, 0.52, 0.0, 10), 2.0, 1e-9);
  // 45 degrees: distance sqrt(2) * 2.
  EXPECT_NEAR(w.castRay(1.0, 0.52, M_PI / 4, 10), 2.0 * std::sqrt(2.0), 1e-9);
  EXPECT_TRUE(std::isinf(w.castRay(1.0, 0.52, M_PI, 10)));  // away from the wall
  EXPECT_TRUE(std::isinf(w.castRay(1.0, 0.52, 0.0, 1.5)));  // beyond the max range
  EXPECT_EQ(w.castRay(3.05, 0.5, 0.0, 10), 0.0);            // starts inside
}

TEST(OccupancyWorld, ClearanceAndDiscCollision) {
  OccupancyWorld w = OccupancyWorld::empty(0.02, 0, 0, 100, 100);
  w.fillRectangle(1.0, 0, 2.0, 2.0);
  EXPECT_NEAR(w.clearance(0.7, 1.0, 1.0), 0.3, 1e-9);
  EXPECT_FALSE(w.discCollides(0.7, 1.0, 0.25));
  EXPECT_TRUE(w.discCollides(0.7, 1.0, 0.35));
  EXPECT_TRUE(std::isinf(w.clearance(0.2, 1.0, 0.5)));
  EXPECT_THROW(OccupancyWorld::empty(0.0, 0, 0, 10, 10), dpmap::InvalidArgument);
  EXPECT_THROW(OccupancyWorld::empty(0.1, 0, 0, 0, 10), dpmap::InvalidArgument);
}
