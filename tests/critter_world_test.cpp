#include "critter/critter_world.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>

#include "test_util.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
// Sense values are computed in double precision from exact geometry; 1e-12 allows for the
// rounding of a few operations on numbers near 100.
constexpr double kTol = 1e-12;

// An empty 100 x 100 room, a sonar range (100) long enough not to saturate at its centre, and
// the food tucked near the left wall at (1.5, 60), away from the rays the tests use.
CritterWorldOptions empty_room() {
  CritterWorldOptions o;
  o.obstacles.clear();
  o.sonar_range = 100.0;
  o.food_x = 1.5;
  o.food_y = 60.0;
  return o;
}

std::vector<double> senses_of(const CritterWorld& world) {
  std::vector<double> s(CritterWorld::kSenses);
  world.sense(s);
  return s;
}

double sonar(const CritterWorld& world, int k) {
  return senses_of(world)[1 + k];
}

void act(CritterWorld& world, double turn, double advance) {
  const double a[2] = {turn, advance};
  world.act(a);
}

TEST(CritterWorld, SonarRangesInAnEmptyRoomFromTheCentre) {
  CritterWorld world(empty_room());
  world.place(50, 50, 0);
  // Front, right, back and left walls are 50 cells away; the diagonals 50 sqrt 2; sonar 1, 22.5
  // degrees clockwise from the front, meets the east wall at 50 / cos 22.5.
  EXPECT_NEAR(sonar(world, 0), 0.50, kTol);
  EXPECT_NEAR(sonar(world, 4), 0.50, kTol);
  EXPECT_NEAR(sonar(world, 8), 0.50, kTol);
  EXPECT_NEAR(sonar(world, 12), 0.50, kTol);
  EXPECT_NEAR(sonar(world, 2), 0.5 * std::sqrt(2.0), kTol);
  EXPECT_NEAR(sonar(world, 1), 0.5 / std::cos(22.5 * kDeg), kTol);
  EXPECT_NEAR(sonar(world, 15), 0.5 / std::cos(22.5 * kDeg), kTol);
}

TEST(CritterWorld, SonarsAreNumberedClockwiseFromTheFront) {
  CritterWorld world(empty_room());
  // Facing north from 20 cells east of the west wall: the front sees the north wall 50 away,
  // clockwise a quarter turn (sonar 4) is east, 80 away; sonar 12 is west, 20 away.
  world.place(20, 50, 90 * kDeg);
  EXPECT_NEAR(sonar(world, 0), 0.50, kTol);
  EXPECT_NEAR(sonar(world, 4), 0.80, kTol);
  EXPECT_NEAR(sonar(world, 8), 0.50, kTol);
  EXPECT_NEAR(sonar(world, 12), 0.20, kTol);
}

TEST(CritterWorld, SonarSaturatesAtItsRange) {
  CritterWorldOptions o = empty_room();
  o.sonar_range = 40.0;
  CritterWorld world(o);
  world.place(80, 50, 0);
  EXPECT_NEAR(sonar(world, 0), 0.5, kTol);  // the east wall, 20 away
  EXPECT_EQ(sonar(world, 8), 1.0);          // the west wall, 80 away
}

TEST(CritterWorld, SonarSeesAnObstacle) {
  CritterWorldOptions o = empty_room();
  o.obstacles = {{60, 40, 70, 60}};
  CritterWorld world(o);
  world.place(50, 50, 0);
  // The near face is at x = 60: 10 cells ahead, 10 / cos 22.5 along sonars 1 and 15 (which
  // meet it at y = 50 -+ 4.14, inside the face).
  EXPECT_NEAR(sonar(world, 0), 0.10, kTol);
  EXPECT_NEAR(sonar(world, 1), 0.10 / std::cos(22.5 * kDeg), kTol);
  EXPECT_NEAR(sonar(world, 15), 0.10 / std::cos(22.5 * kDeg), kTol);
  EXPECT_NEAR(sonar(world, 4), 0.50, kTol);  // south, past the obstacle
  EXPECT_NEAR(world.ray_distance(50, 50, 0), 10.0, kTol);
  EXPECT_NEAR(world.ray_distance(75, 50, kPi), 5.0, kTol);
}

TEST(CritterWorld, SonarSeesTheFoodButTheCritterWalksOverIt) {
  CritterWorldOptions o = empty_room();
  o.food_x = 50;
  o.food_y = 70;
  o.food_radius = 1.0;
  CritterWorld world(o);
  world.place(50, 50, 90 * kDeg);
  EXPECT_NEAR(sonar(world, 0), 0.19, kTol);  // the disc's edge, 20 - 1 cells ahead
  for (int step = 0; step < 4; ++step) act(world, 0.0, 1.0);
  EXPECT_NEAR(world.state()[1], 70.0, kTol);  // standing on the food centre
  EXPECT_NEAR(sonar(world, 0), 0.30, kTol);   // from inside the disc the north wall is seen
}

TEST(CritterWorld, CompassIsTheHeadingOver180DegreesAndWraps) {
  CritterWorld world(empty_room());
  world.place(50, 50, 90 * kDeg);
  EXPECT_NEAR(senses_of(world)[20], 0.5, kTol);
  world.place(50, 50, 170 * kDeg);
  act(world, 1.0, 0.0);  // +22.5 degrees: 192.5 wraps to -167.5
  EXPECT_NEAR(senses_of(world)[20], -167.5 / 180.0, kTol);
  act(world, -1.0, 0.0);  // back across the wrap
  EXPECT_NEAR(senses_of(world)[20], 170.0 / 180.0, kTol);
  world.place(50, 50, kPi);
  EXPECT_EQ(senses_of(world)[20], 1.0);  // exactly 180 degrees reads +1, not -1
}

TEST(CritterWorld, AtFoodInsideTheSevenBySevenSquareOnly) {
  CritterWorldOptions o = empty_room();
  o.food_x = 50;
  o.food_y = 50;
  CritterWorld world(o);
  world.place(50 + 3.4, 50 - 3.4, 0);
  EXPECT_EQ(senses_of(world)[0], 1.0);
  world.place(50 - 3.5, 50 + 3.5, 0);
  EXPECT_EQ(senses_of(world)[0], 1.0);
  world.place(50 + 3.6, 50, 0);
  EXPECT_EQ(senses_of(world)[0], 0.0);
  world.place(50, 50 - 3.6, 0);
  EXPECT_EQ(senses_of(world)[0], 0.0);
}

TEST(CritterWorld, SmellIsOneAtTheFoodAndFallsWithDistance) {
  CritterWorldOptions o = empty_room();
  o.food_x = 30;
  o.food_y = 50;
  CritterWorld world(o);
  world.place(30, 50, 0);
  EXPECT_EQ(senses_of(world)[17], 1.0);
  double previous = 1.0;
  for (double d = 1; d <= 65; d += 4) {
    world.place(30 + d, 50, 0);
    const double smell = senses_of(world)[17];
    EXPECT_LT(smell, previous) << "at distance " << d;
    EXPECT_GT(smell, 0.0);
    previous = smell;
  }
  EXPECT_NEAR(previous, std::exp(-65.0 / o.smell_falloff), kTol);
}

TEST(CritterWorld, PositionIsScaledToPlusMinusOne) {
  CritterWorld world(empty_room());
  world.place(25, 90, 0);
  EXPECT_NEAR(senses_of(world)[18], -0.5, kTol);
  EXPECT_NEAR(senses_of(world)[19], 0.8, kTol);
}

TEST(CritterWorld, TurnIsLimitedTo22Point5Degrees) {
  CritterWorld world(empty_room());
  world.place(50, 50, 0);
  act(world, 1.0, 0.0);
  EXPECT_NEAR(world.state()[2], 22.5 * kDeg, kTol);
  act(world, -1.0, 0.0);
  act(world, -1.0, 0.0);
  EXPECT_NEAR(world.state()[2], -22.5 * kDeg, kTol);
  act(world, 0.5, 0.0);
  EXPECT_NEAR(world.state()[2], -11.25 * kDeg, kTol);
  EXPECT_NEAR(world.state()[0], 50.0, 0.0);  // no advance: the position is untouched
}

TEST(CritterWorld, AdvanceIsLimitedToFiveCellsAndNoneWhenNegative) {
  CritterWorld world(empty_room());
  world.place(50, 50, 0);
  act(world, 0.0, 1.0);
  EXPECT_NEAR(world.state()[0], 55.0, kTol);
  act(world, 0.0, 0.5);
  EXPECT_NEAR(world.state()[0], 57.5, kTol);
  act(world, 0.0, -0.7);
  act(world, 0.0, -1.0);
  act(world, 0.0, 0.0);
  EXPECT_EQ(world.state()[0], 57.5);
  // The turn comes first, then the advance along the new heading.
  world.place(50, 50, 0);
  act(world, 1.0, 1.0);
  EXPECT_NEAR(world.state()[0], 50 + 5 * std::cos(22.5 * kDeg), kTol);
  EXPECT_NEAR(world.state()[1], 50 + 5 * std::sin(22.5 * kDeg), kTol);
}

TEST(CritterWorld, StopsAtAWallOrSlidesAlongIt) {
  // Heading 45 degrees from 2 cells short of the east limit (x = 99 for a body of radius 1):
  // the step is (3.54, 3.54). Stopping ends at the wall after 2 cells in x and 2 in y; sliding
  // keeps the whole y part of the step.
  const double leg = 5.0 / std::sqrt(2.0);
  CritterWorldOptions o = empty_room();
  o.wall_contact = WallContact::stop;
  CritterWorld stop(o);
  stop.place(97, 50, 45 * kDeg);
  act(stop, 0.0, 1.0);
  EXPECT_NEAR(stop.state()[0], 99.0, 1e-8);
  EXPECT_NEAR(stop.state()[1], 52.0, 1e-8);
  EXPECT_LE(stop.state()[0], 99.0);

  o.wall_contact = WallContact::slide;
  CritterWorld slide(o);
  slide.place(97, 50, 45 * kDeg);
  act(slide, 0.0, 1.0);
  EXPECT_NEAR(slide.state()[0], 99.0, 1e-8);
  EXPECT_NEAR(slide.state()[1], 50.0 + leg, 1e-8);
}

TEST(CritterWorld, AlignTurnsTheHeadingAlongTheWall) {
  CritterWorldOptions o = empty_room();
  o.wall_contact = WallContact::align;
  CritterWorld world(o);
  // As in the slide case, then the heading is north, along the east wall.
  world.place(97, 50, 45 * kDeg);
  act(world, 0.0, 1.0);
  EXPECT_NEAR(world.state()[0], 99.0, 1e-8);
  EXPECT_NEAR(world.state()[1], 50.0 + 5.0 / std::sqrt(2.0), 1e-8);
  EXPECT_NEAR(world.state()[2], 90 * kDeg, kTol);
  // Facing south-west into the floor near the bottom: it turns west.
  world.place(50, 2, -120 * kDeg);
  act(world, 0.0, 1.0);
  EXPECT_NEAR(world.state()[1], 1.0, 1e-8);
  EXPECT_NEAR(world.state()[2], kPi, kTol);
  // No contact, no change of heading.
  world.place(50, 50, 10 * kDeg);
  act(world, 0.0, 1.0);
  EXPECT_NEAR(world.state()[2], 10 * kDeg, kTol);
}

TEST(CritterWorld, SlidesAlongAnObstacleFace) {
  CritterWorldOptions o = empty_room();
  o.obstacles = {{60, 40, 70, 60}};
  o.wall_contact = WallContact::slide;
  CritterWorld world(o);
  // Heading straight into the face x = 60 (x = 59 for the body): no progress, nothing to slide.
  world.place(57, 50, 0);
  act(world, 0.0, 1.0);
  EXPECT_NEAR(world.state()[0], 59.0, 1e-8);
  EXPECT_NEAR(world.state()[1], 50.0, 1e-8);
  // At 60 degrees the step slides up the face.
  world.place(57, 50, 60 * kDeg);
  act(world, 0.0, 1.0);
  EXPECT_NEAR(world.state()[0], 59.0, 1e-8);
  EXPECT_NEAR(world.state()[1], 50.0 + 5 * std::sin(60 * kDeg), 1e-8);
  EXPECT_FALSE(world.blocked_at(world.state()[0], world.state()[1]));
}

TEST(CritterWorld, TankTracksDriveStraightTurnInPlaceOrDriveArcs) {
  CritterWorldOptions o = empty_room();
  o.motor = Motor::tank;
  CritterWorld tank(o);
  EXPECT_EQ(tank.name(), "tank");
  EXPECT_EQ(tank.header().actions, (std::vector<std::string>{"a_left", "a_right"}));
  // Equal speeds: straight ahead, or back.
  tank.place(50, 50, 0);
  act(tank, 1.0, 1.0);
  EXPECT_NEAR(tank.state()[0], 55.0, kTol);
  EXPECT_NEAR(tank.state()[2], 0.0, kTol);
  act(tank, -0.5, -0.5);
  EXPECT_NEAR(tank.state()[0], 52.5, kTol);
  // Opposite speeds: a turn in place, counterclockwise when the right track is faster.
  act(tank, -1.0, 1.0);
  EXPECT_NEAR(tank.state()[0], 52.5, kTol);
  EXPECT_NEAR(tank.state()[2], 22.5 * kDeg, kTol);
  // Anything else: an arc, half the turn before the advance and half after.
  tank.place(50, 50, 0);
  act(tank, 0.0, 1.0);  // turn 11.25 degrees, advance 2.5 cells
  EXPECT_NEAR(tank.state()[2], 11.25 * kDeg, kTol);
  EXPECT_NEAR(tank.state()[0], 50 + 2.5 * std::cos(5.625 * kDeg), kTol);
  EXPECT_NEAR(tank.state()[1], 50 + 2.5 * std::sin(5.625 * kDeg), kTol);
  EXPECT_EQ(nlohmann::json::parse(tank.truth())["motion"]["advance_forward_only"], false);
}

TEST(CritterWorld, NeverInsideAnObstacleOverAMillionRandomSteps) {
  for (WallContact mode : {WallContact::align, WallContact::slide, WallContact::stop}) {
    CritterWorldOptions o;
    o.wall_contact = mode;
    CritterWorld world(o);
    world.reset(7);
    Rng rng(7, 99);
    std::vector<double> s(CritterWorld::kSenses);
    const int steps = mode == WallContact::align ? 1'000'000 : 200'000;
    int bad = 0;
    for (int t = 0; t < steps; ++t) {
      act(world, rng.uniform(-1, 1), rng.uniform(-1, 1));
      const auto state = world.state();
      bad += world.blocked_at(state[0], state[1]) ? 1 : 0;
      if (t % 1000 == 0) {
        world.sense(s);
        for (double v : s) ASSERT_TRUE(v >= -1.0 && v <= 1.0) << "step " << t;
      }
    }
    EXPECT_EQ(bad, 0);
  }
}

TEST(CritterWorld, ResetIsSeededAndLandsInFreeSpace) {
  CritterWorld a, b;
  a.reset(42);
  b.reset(42);
  EXPECT_EQ(a.state(), b.state());
  b.reset(43);
  EXPECT_NE(a.state(), b.state());
  for (std::uint64_t seed = 0; seed < 500; ++seed) {
    a.reset(seed);
    EXPECT_FALSE(a.blocked_at(a.state()[0], a.state()[1]));
  }
}

TEST(CritterWorld, BadActionsAndOptionsAreInputErrors) {
  CritterWorld world;
  const double too_big[2] = {1.5, 0.0};
  EXPECT_EQ(test::input_error_of([&] { world.act(too_big); }),
            "critter action 0 is 1.5, outside [-1, 1]");
  const double one[1] = {0.0};
  EXPECT_EQ(test::input_error_of([&] { world.act(one); }),
            "the critter takes 2 action components (turn, advance), got 1");
  CritterWorldOptions o;
  o.sonar_range = -1;
  EXPECT_EQ(test::input_error_of([&] { CritterWorld bad(o); }),
            "critter world option sonar_range must be a positive number, got -1");
  EXPECT_EQ(test::input_error_of([&] { world.place(31, 26, 0); }),
            "critter world: the critter cannot stand at (31, 26): it would overlap a wall or an "
            "obstacle");
}

TEST(CritterWorld, TruthNamesEveryComponent) {
  CritterWorld world;
  const auto truth = nlohmann::json::parse(world.truth());
  ASSERT_EQ(truth["senses"].size(), 21u);
  EXPECT_EQ(truth["senses"][0]["kind"], "at-food");
  for (int k = 0; k < 16; ++k) {
    EXPECT_EQ(truth["senses"][1 + k]["kind"], "sonar");
    EXPECT_DOUBLE_EQ(truth["senses"][1 + k]["direction_deg"].get<double>(), -22.5 * k);
  }
  EXPECT_EQ(truth["senses"][17]["kind"], "smell");
  EXPECT_EQ(truth["senses"][18]["kind"], "position");
  EXPECT_EQ(truth["senses"][19]["kind"], "position");
  EXPECT_EQ(truth["senses"][20]["kind"], "compass");
  EXPECT_EQ(truth["actions"][0]["kind"], "turn");
  EXPECT_EQ(truth["actions"][1]["kind"], "advance");
  EXPECT_EQ(world.header().senses.size(), 21u);
}

}  // namespace
}  // namespace critter
