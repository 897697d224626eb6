#pragma once
// Rigs of cameras: synchronised bundles, correspondence across views, triangulation,
// registration with the tip's expected error, and the sphere method on a rig.

#include <otrack/methods/rig_sphere_method.hpp>
#include <otrack/multiview/correspondence.hpp>
#include <otrack/multiview/registration.hpp>
#include <otrack/multiview/rig_geometry.hpp>
#include <otrack/multiview/rig_spheres.hpp>
#include <otrack/multiview/triangulation.hpp>
#include <otrack/sources/rig_source.hpp>
