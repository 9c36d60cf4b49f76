#pragma once
// The core's bridge to libapriltag (C), private to src/: no public header names a libapriltag
// type, so a program that links the core needs no libapriltag headers.

#include <apriltag/apriltag.h>

#include <memory>

#include "markerservo/core/apriltag_family.hpp"

namespace markerservo {

/// Destroys a libapriltag family with its own family's destructor.
struct AprilTagFamilyDestroy {
  AprilTagFamily family;
  void operator()(apriltag_family_t* f) const;
};

using AprilTagFamilyPtr = std::unique_ptr<apriltag_family_t, AprilTagFamilyDestroy>;

/// libapriltag's family of that name, created; never null (throws Error when libapriltag
/// cannot create it).
[[nodiscard]] AprilTagFamilyPtr make_apriltag_family(AprilTagFamily family);

}  // namespace markerservo
