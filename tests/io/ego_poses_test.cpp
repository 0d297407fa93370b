#include <catch2/catch.hpp>

#include <string>

#include "sphereocc/io/ego_poses.hpp"

using namespace sphereocc;

namespace {
const std::string identity_rows = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";

std::string doc(const std::string& frames) {
  return R"({"format": "sphereocc-ego-poses", "version": 1, "frames": [)" + frames + "]}";
}

std::string frame(const std::string& key, const std::string& scene, const std::string& time,
                  const std::string& ego = identity_rows, const std::string& extra = "") {
  return R"({"key": ")" + key + R"(", "scene": ")" + scene + R"(", "timestamp": )" + time + R"(, "ego_to_global": )" +
         ego + extra + "}";
}
}  // namespace

TEST_CASE("parse_ego_poses reads frames, lidar_to_ego defaulting to identity", "[io]") {
  const std::string yaw90 = "[[0,-1,0,10.5],[1,0,0,-2],[0,0,1,0.25],[0,0,0,1]]";
  const auto poses = io::parse_ego_poses(
      doc(frame("a", "scene-1", "1533151603547590", yaw90, R"(, "lidar_to_ego": )" + yaw90 + R"(, "other": 1)") + "," +
          frame("b", "scene-1", "7")),
      "poses.json");
  REQUIRE(poses.size() == 2);
  CHECK(poses[0].key == "a");
  CHECK(poses[0].timestamp == 1533151603547590);
  CHECK(poses[0].ego_to_global[1] == -1);
  CHECK(poses[0].ego_to_global[3] == 10.5);
  CHECK(poses[0].lidar_to_ego == poses[0].ego_to_global);
  CHECK(poses[1].lidar_to_ego == io::identity_matrix);
}

TEST_CASE("parse_ego_poses rejects hostile files naming the file and frame", "[io]") {
  auto rejects = [](const std::string& text, const std::string& message) {
    INFO(text);
    CHECK_THROWS_WITH(io::parse_ego_poses(text, "poses.json"),
                      Catch::StartsWith("poses.json: ") && Catch::Contains(message));
  };
  rejects("", "");
  rejects("{", "");
  rejects(R"({"format": "x", "version": 1, "frames": []})", "format");
  rejects(R"({"format": "sphereocc-ego-poses", "version": 2, "frames": []})", "version");
  rejects(doc(frame("a", "s", "1") + "," + frame("a", "s", "2")), "frame 1: key 'a' appears twice");
  rejects(doc(frame("a", "s", "1") + "," + frame("b", "s", "1")), "two frames at timestamp 1");
  rejects(doc(frame("", "s", "1")), "empty key");
  rejects(doc(frame("a", "s", "1.5")), "integer");
  rejects(doc(R"({"key": "a", "scene": "s", "timestamp": 1})"), "ego_to_global");
  rejects(doc(frame("a", "s", "1", "[[1,0,0,0],[0,1,0,0],[0,0,1,0]]")), "4 rows");
  rejects(doc(frame("a", "s", "1", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0]]")), "4 numbers");
  rejects(doc(frame("a", "s", "1", "[[1,0,0,null],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")), "finite");
  rejects(doc(frame("a", "s", "1", "[[1,0,0,1e300],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")), "1e9");
  rejects(doc(frame("a", "s", "1", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]")), "last row");
  rejects(doc(frame("a", "s", "1", "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")), "orthonormal");
  rejects(doc(frame("a", "s", "1", "[[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")), "reflection");
  rejects(doc(frame("a", "s", "1", identity_rows, R"(, "lidar_to_ego": "no")")), "array");
  CHECK_THROWS_WITH(io::read_ego_poses("/nonexistent/poses.json"), Catch::StartsWith("/nonexistent/poses.json: "));
}
