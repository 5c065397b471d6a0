// The tutorial's helpers, transliterated from the "Rotations" chapter of
// opengl-tutorial.org (../shared/seed/) onto GLM 0.9.9 in float, defects and
// all. Regression tests run each property on these as well as on rotsync's
// functions: the property must hold for rotsync and fail for the tutorial,
// which proves the test can see the defect. Never use these outside tests.
#pragma once

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/norm.hpp>

namespace rotsync::math::testing::tutorial {

inline glm::quat RotationBetweenVectors(glm::vec3 start, glm::vec3 dest) {
  start = glm::normalize(start);
  dest = glm::normalize(dest);
  const float cosTheta = glm::dot(start, dest);
  glm::vec3 rotationAxis;
  if (cosTheta < -1 + 0.001f) {
    rotationAxis = glm::cross(glm::vec3(0.0f, 0.0f, 1.0f), start);
    if (glm::length2(rotationAxis) < 0.01f) {
      rotationAxis = glm::cross(glm::vec3(1.0f, 0.0f, 0.0f), start);
    }
    rotationAxis = glm::normalize(rotationAxis);
    // The published code passes degrees; GLM >= 0.9.7 takes radians.
    return glm::angleAxis(180.0f, rotationAxis);
  }
  rotationAxis = glm::cross(start, dest);
  const float s = std::sqrt((1 + cosTheta) * 2);
  const float invs = 1 / s;
  return glm::quat(s * 0.5f, rotationAxis.x * invs, rotationAxis.y * invs,
                   rotationAxis.z * invs);
}

inline glm::quat LookAt(glm::vec3 direction, glm::vec3 desiredUp) {
  if (glm::length2(direction) < 0.0001f) return glm::quat();
  const glm::vec3 right = glm::cross(direction, desiredUp);
  desiredUp = glm::cross(right, direction);
  const glm::quat rot1 =
      RotationBetweenVectors(glm::vec3(0.0f, 0.0f, 1.0f), direction);
  const glm::vec3 newUp = rot1 * glm::vec3(0.0f, 1.0f, 0.0f);
  const glm::quat rot2 = RotationBetweenVectors(newUp, desiredUp);
  return rot2 * rot1;
}

inline glm::quat RotateTowards(glm::quat q1, glm::quat q2, float maxAngle) {
  if (maxAngle < 0.001f) return q1;
  float cosTheta = glm::dot(q1, q2);
  if (cosTheta > 0.9999f) return q2;
  if (cosTheta < 0) {
    q1 = q1 * -1.0f;
    cosTheta *= -1.0f;
  }
  float angle = std::acos(cosTheta);
  if (angle < maxAngle) return q2;
  const float fT = maxAngle / angle;
  angle = maxAngle;
  glm::quat res = (std::sin((1.0f - fT) * angle) * q1 +
                   std::sin(fT * angle) * q2) /
                  std::sin(angle);
  return glm::normalize(res);
}

}  // namespace rotsync::math::testing::tutorial
