#include "calmride/render/scene.hpp"

#include "calmride/core/enum_names.hpp"

#include "calmride/core/constants.hpp"

#include "calmride/core/input_error.hpp"

#include "calmride/scenarios/surface.hpp"

#include <GL/gl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace calmride::render {
namespace {

constexpr double kShoulder = 0.6;  // m of asphalt beyond each lane edge

void quad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d,
          const Eigen::Vector3d& n) {
  glNormal3d(n.x(), n.y(), n.z());
  glVertex3d(a.x(), a.y(), a.z());
  glVertex3d(b.x(), b.y(), b.z());
  glVertex3d(c.x(), c.y(), c.z());
  glVertex3d(d.x(), d.y(), d.z());
}

// An axis-aligned box centred at the origin of the current modelview.
void box(double lx, double ly, double lz) {
  const double x = lx / 2, y = ly / 2, z = lz / 2;
  glBegin(GL_QUADS);
  quad({x, -y, -z}, {x, y, -z}, {x, y, z}, {x, -y, z}, {1, 0, 0});
  quad({-x, y, -z}, {-x, -y, -z}, {-x, -y, z}, {-x, y, z}, {-1, 0, 0});
  quad({-x, y, -z}, {-x, y, z}, {x, y, z}, {x, y, -z}, {0, 1, 0});
  quad({-x, -y, z}, {-x, -y, -z}, {x, -y, -z}, {x, -y, z}, {0, -1, 0});
  quad({-x, -y, z}, {x, -y, z}, {x, y, z}, {-x, y, z}, {0, 0, 1});
  quad({-x, y, -z}, {x, y, -z}, {x, -y, -z}, {-x, -y, -z}, {0, 0, -1});
  glEnd();
}

// A convex six-faced solid: b = bottom corners, t = top corners, each in the
// order rear-right, front-right, front-left, rear-left (x forward, y left).
void hexahedron(const std::array<Eigen::Vector3d, 4>& b, const std::array<Eigen::Vector3d, 4>& t) {
  auto face = [](const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& r,
                 const Eigen::Vector3d& u) {
    quad(p, q, r, u, (q - p).cross(u - p).normalized());  // counter-clockwise seen from outside
  };
  glBegin(GL_QUADS);
  face(b[0], b[3], b[2], b[1]);  // bottom
  face(t[0], t[1], t[2], t[3]);  // top
  face(b[1], b[2], t[2], t[1]);  // front (windscreen)
  face(b[3], b[0], t[0], t[3]);  // rear
  face(b[0], b[1], t[1], t[0]);  // right
  face(b[2], b[3], t[3], t[2]);  // left
  glEnd();
}

// A wheel: a 16-sided prism around the local y axis, with a light stripe so rolling shows.
void wheel(double radius, double width) {
  const int n = 16;
  for (int i = 0; i < n; ++i) {
    const double a0 = core::kTwoPi * i / n, a1 = core::kTwoPi * (i + 1) / n;
    if (i == 0)
      glColor3f(0.75f, 0.75f, 0.75f);
    else
      glColor3f(0.08f, 0.08f, 0.09f);
    glBegin(GL_QUADS);
    quad({radius * std::cos(a0), -width / 2, radius * std::sin(a0)},
         {radius * std::cos(a1), -width / 2, radius * std::sin(a1)},
         {radius * std::cos(a1), width / 2, radius * std::sin(a1)},
         {radius * std::cos(a0), width / 2, radius * std::sin(a0)},
         {std::cos(0.5 * (a0 + a1)), 0, std::sin(0.5 * (a0 + a1))});
    glEnd();
  }
  glColor3f(0.35f, 0.35f, 0.38f);
  for (double side : {-1.0, 1.0}) {
    glBegin(GL_TRIANGLE_FAN);
    glNormal3d(0, side, 0);
    glVertex3d(0, side * width / 2, 0);
    for (int i = 0; i <= n; ++i) {
      const double a = core::kTwoPi * (side > 0 ? i : n - i) / n;
      glVertex3d(radius * std::cos(a), side * width / 2, radius * std::sin(a));
    }
    glEnd();
  }
}

void load(const Eigen::Matrix4d& m) { glLoadMatrixd(m.data()); }  // Eigen is column-major, as GL wants

// Height of the road (m) at station s and lateral offset: the route's surface, 0 without a route.
double road_height(const RunData& run, double s, double offset) {
  return run.route ? run.route->surface_at(s, offset).z : 0.0;
}

// The lowest point of the road: the ground plane lies just below it.
double lowest_road(const RunData& run) {
  double low = 0.0;
  if (!run.route) return low;
  for (const planner::PlanRow& r : run.plan.rows) low = std::min(low, road_height(run, r.s, r.offset));
  for (const scenarios::LaneStrip& lane : run.route->scenario().lanes_drawn)
    for (const auto* edge : {&lane.left, &lane.right})
      for (const Eigen::Vector3d& p : *edge) low = std::min(low, p.z());
  return low;
}

// Grass far beyond the planned path (m), just below the road's lowest point.
void draw_ground(const RunData& run) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const planner::PlanRow& r : run.plan.rows)
    x0 = std::min(x0, r.x), x1 = std::max(x1, r.x), y0 = std::min(y0, r.y), y1 = std::max(y1, r.y);
  const double margin = 2000.0, z = lowest_road(run) - 0.02;
  glColor3f(0.42f, 0.55f, 0.33f);
  glEnable(GL_POLYGON_OFFSET_FILL);  // furthest back of the layers: ground, asphalt, markings (draw_road)
  glPolygonOffset(4.0f, 8.0f);
  glBegin(GL_QUADS);
  quad({x0 - margin, y0 - margin, z}, {x1 + margin, y0 - margin, z}, {x1 + margin, y1 + margin, z},
       {x0 - margin, y1 + margin, z}, {0, 0, 1});
  glEnd();
  glDisable(GL_POLYGON_OFFSET_FILL);
}

// Roundabout carriageways and raised central islands: full circles around each circulation arc.
void draw_roundabouts(const scenarios::Route& route) {
  double s_start = 0.0;
  for (const scenarios::Primitive& prim : route.scenario().primitives) {
    const bool circulation = prim.roundabout >= 0 && prim.curvature > 0.0;
    if (circulation) {
      const scenarios::CentrePoint c = route.at(s_start);
      const double radius = 1.0 / prim.curvature;
      const Eigen::Vector2d centre = c.position() + radius * c.left_normal();
      const double outer = radius + prim.lane_width / 2.0 + kShoulder, inner = radius - prim.lane_width / 2.0;
      glColor3f(0.24f, 0.24f, 0.26f);
      glEnable(GL_POLYGON_OFFSET_FILL);  // behind the paths, as the road (draw_road)
      glPolygonOffset(2.0f, 4.0f);
      glBegin(GL_QUAD_STRIP);
      glNormal3d(0, 0, 1);
      for (int i = 0; i <= 96; ++i) {
        const double t = core::kTwoPi * i / 96;
        glVertex3d(centre.x() + inner * std::cos(t), centre.y() + inner * std::sin(t), 0.0);
        glVertex3d(centre.x() + outer * std::cos(t), centre.y() + outer * std::sin(t), 0.0);
      }
      glEnd();
      glDisable(GL_POLYGON_OFFSET_FILL);
      glColor3f(0.30f, 0.50f, 0.25f);  // central island, raised slightly
      glBegin(GL_TRIANGLE_FAN);
      glNormal3d(0, 0, 1);
      glVertex3d(centre.x(), centre.y(), 0.02);
      for (int i = 0; i <= 96; ++i) {
        const double t = core::kTwoPi * i / 96;
        glVertex3d(centre.x() + (inner - 0.3) * std::cos(t), centre.y() + (inner - 0.3) * std::sin(t), 0.02);
      }
      glEnd();
    }
    s_start += prim.length;
  }
}

// A lateral offset from the centre line, + left: `half_widths` half lane widths plus `metres`.
struct LaneOffset {
  double half_widths, metres;
};

// A strip along the route over [s0, s1] between two lateral offsets, `z` above the road's surface.
void strip(const scenarios::Route& route, double s0, double s1, double step, LaneOffset a, LaneOffset b, double z) {
  const int n = std::max(1, static_cast<int>(std::ceil((s1 - s0) / step)));
  glBegin(GL_QUAD_STRIP);
  glNormal3d(0, 0, 1);
  for (int i = 0; i <= n; ++i) {
    const double s = s0 + (s1 - s0) * i / n;
    const scenarios::CentrePoint c = route.at(s);
    const double half = route.lane_width_at(s) / 2.0;
    for (const LaneOffset& side : {a, b}) {
      const double offset = side.half_widths * half + side.metres;
      const Eigen::Vector2d p = c.position() + offset * c.left_normal();
      glVertex3d(p.x(), p.y(), z + route.surface_at(s, offset).z);
    }
  }
  glEnd();
}

// Imported roads: every lane of the roads on the route, coloured by its type,
// with white edge lines (0.15 m) along its edges, at the road's height.
void draw_lanes(const std::vector<scenarios::LaneStrip>& lanes) {
  auto colour = [](const std::string& type) {
    if (type == "sidewalk" || type == "curb")
      glColor3f(0.62f, 0.62f, 0.60f);
    else if (type == "shoulder" || type == "border" || type == "stop" || type == "parking" || type == "restricted")
      glColor3f(0.36f, 0.35f, 0.33f);
    else if (type == "biking")
      glColor3f(0.55f, 0.30f, 0.28f);
    else
      glColor3f(0.24f, 0.24f, 0.26f);  // driving lanes, ramps and the rest: asphalt
  };
  auto band = [](const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b, double lift) {
    glBegin(GL_QUAD_STRIP);
    glNormal3d(0, 0, 1);
    for (std::size_t i = 0; i < a.size(); ++i) {
      glVertex3d(a[i].x(), a[i].y(), a[i].z() + lift);
      glVertex3d(b[i].x(), b[i].y(), b[i].z() + lift);
    }
    glEnd();
  };
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(2.0f, 4.0f);
  for (const scenarios::LaneStrip& lane : lanes) {
    if (lane.type == "none") continue;
    colour(lane.type);
    band(lane.left, lane.right, 0.001);
  }
  glPolygonOffset(1.0f, 2.0f);
  glColor3f(0.95f, 0.95f, 0.92f);
  for (const scenarios::LaneStrip& lane : lanes) {
    if (lane.type == "none") continue;
    for (const auto* edge : {&lane.left, &lane.right}) {
      std::vector<Eigen::Vector3d> inner(*edge);
      const auto* other = edge == &lane.left ? &lane.right : &lane.left;
      for (std::size_t i = 0; i < inner.size(); ++i) {  // 0.15 m into the lane
        const Eigen::Vector3d across = (*other)[i] - (*edge)[i];
        const double width = across.head<2>().norm();
        if (width > 1e-9) inner[i] += across * std::min(1.0, 0.15 / width);
      }
      band(*edge, inner, 0.005);
    }
  }
  glDisable(GL_POLYGON_OFFSET_FILL);
}

// The lane plus shoulders, and the lane edge markings (0.15 m wide) except
// along a roundabout's circulation, whose carriageway is open to the island
// and to the other entries. Road polygons are pushed back in depth (polygon
// offset: asphalt more than markings), so the paths above them never z-fight,
// however far away.
void draw_road(const scenarios::Route& route) {
  const double step = 1.0;  // m between cross-sections
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(2.0f, 4.0f);
  glColor3f(0.24f, 0.24f, 0.26f);
  strip(route, 0.0, route.length(), step, {1.0, kShoulder}, {-1.0, -kShoulder}, 0.001);
  glPolygonOffset(1.0f, 2.0f);
  glColor3f(0.95f, 0.95f, 0.92f);
  double s0 = 0.0, marked_from = 0.0;
  auto mark = [&](double to) {
    if (to <= marked_from) return;
    strip(route, marked_from, to, step, {1.0, -0.15}, {1.0, 0.0}, 0.005);
    strip(route, marked_from, to, step, {-1.0, 0.15}, {-1.0, 0.0}, 0.005);
  };
  for (const scenarios::Primitive& prim : route.scenario().primitives) {
    if (prim.roundabout >= 0 && prim.curvature > 0.0) {  // circulation: no lane edges
      mark(s0);
      marked_from = s0 + prim.length;
    }
    s0 += prim.length;
  }
  mark(route.length());
  glDisable(GL_POLYGON_OFFSET_FILL);
}

// The planned path and, with a log, the driven one over it, unlit, on the road.
// Painted without depth test or depth writes over the flat layers drawn before
// them (ground, road, markings, islands): no z-fighting at any distance, the
// achieved line always over the planned one, and the car, drawn later with
// depth test against the road, still hides them.
void draw_paths(const RunData& run) {
  glDisable(GL_LIGHTING);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  glLineWidth(3.0f);
  glColor3f(0.15f, 0.40f, 0.95f);
  glBegin(GL_LINE_STRIP);
  for (const planner::PlanRow& r : run.plan.rows) glVertex3d(r.x, r.y, road_height(run, r.s, r.offset) + 0.03);
  glEnd();
  if (run.log) {
    glColor3f(1.0f, 0.55f, 0.05f);
    glLineWidth(2.0f);
    glBegin(GL_LINE_STRIP);
    // The driven path on the road: the road's height where the car projects onto the route.
    std::optional<scenarios::RoadSurface> surface;
    if (run.route && !run.route->flat()) surface.emplace(*run.route);
    std::size_t hint = static_cast<std::size_t>(-1);
    for (const tracking::LogRow& r : run.log->rows)
      glVertex3d(r.x, r.y, (surface ? surface->at(r.x, r.y, hint).z : 0.0) + 0.04);
    glEnd();
  }
  glDepthMask(GL_TRUE);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_LIGHTING);
}

// The goal region: translucent green on the road, its outline darker (polygons drawn as fans
// from their first vertex: exact for the convex goal shapes CommonRoad files give).
void draw_goal(const std::vector<std::vector<Eigen::Vector2d>>& outlines) {
  glDisable(GL_LIGHTING);
  glDepthMask(GL_FALSE);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  for (const std::vector<Eigen::Vector2d>& o : outlines) {
    glColor4fv(SceneRenderer::goal_colour);
    glBegin(GL_TRIANGLE_FAN);
    for (const Eigen::Vector2d& p : o) glVertex3d(p.x(), p.y(), 0.05);
    glEnd();
    glColor4f(0.05f, 0.45f, 0.12f, 1.0f);
    glLineWidth(2.0f);
    glBegin(GL_LINE_LOOP);
    for (const Eigen::Vector2d& p : o) glVertex3d(p.x(), p.y(), 0.06);
    glEnd();
  }
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  glEnable(GL_LIGHTING);
}

// The planned footprint at t as an outline on the road: white, red from the first collision on.
void draw_planned_footprint(const RunData& run, double t) {
  if (!run.world || run.world->planned_box.length <= 0.0) return;
  const VehiclePose p = run.planned_at(t);
  const scenarios::Footprint& box = run.world->planned_box;
  const scenarios::Shape outline =
      scenarios::placed(scenarios::rectangle(box.length, box.width, Eigen::Vector2d(box.centre_ahead, 0.0)),
                        p.position.x(), p.position.y(), p.heading);
  const bool hit = run.world->first_collision && t >= *run.world->first_collision;
  glDisable(GL_LIGHTING);
  glDisable(GL_DEPTH_TEST);
  glLineWidth(3.0f);
  hit ? glColor3fv(SceneRenderer::collision_colour) : glColor3f(1.0f, 1.0f, 1.0f);
  glBegin(GL_LINE_LOOP);
  for (const Eigen::Vector2d& v : outline.vertices) glVertex3d(v.x(), v.y(), 0.08);
  glEnd();
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_LIGHTING);
}

// The plan followed at time t, from the car to its end: wider than the paths
// under it and, like them, painted over the road without depth test.
void draw_horizon(const RunData& run, const planner::Plan& plan, double t, const VehiclePose& car) {
  glDisable(GL_LIGHTING);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  glLineWidth(5.0f);
  glColor3fv(SceneRenderer::horizon_colour);
  glBegin(GL_LINE_STRIP);
  glVertex3d(car.position.x(), car.position.y(), car.position.z() - run.vehicle.cog_height + 0.05);
  for (const planner::PlanRow& r : plan.rows)
    if (r.t > t) glVertex3d(r.x, r.y, road_height(run, r.s, r.offset) + 0.05);
  glEnd();
  glDepthMask(GL_TRUE);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_LIGHTING);
}

}  // namespace

CameraKind parse_camera(const std::string& text, const std::string& source) {
  static constexpr std::array<core::EnumName<CameraKind>, 3> names{
      {{"chase", CameraKind::chase}, {"top", CameraKind::top}, {"overview", CameraKind::overview}}};
  return core::parse_enum(names, text, source, "camera");
}

Camera camera_for(CameraKind kind, const RunData& run, const VehiclePose& pose, double smoothed_heading,
                  double aspect) {
  Camera c;
  const Eigen::Vector3d ground(pose.position.x(), pose.position.y(),
                               pose.position.z() - run.vehicle.cog_height);  // the road under the car
  if (kind == CameraKind::chase) {
    const Eigen::Vector3d dir(std::cos(smoothed_heading), std::sin(smoothed_heading), 0.0);
    // Behind and above, looking down past the car so it sits above the plots.
    c.eye = ground - 12.0 * dir + Eigen::Vector3d(0, 0, 5.0);
    c.target = ground + 5.0 * dir + Eigen::Vector3d(0, 0, -1.5);
    c.vertical_fov = 0.85;
  } else if (kind == CameraKind::top) {
    c.eye = ground + Eigen::Vector3d(0, 0, 45.0);
    c.target = ground;
    c.up = Eigen::Vector3d(std::cos(pose.heading), std::sin(pose.heading), 0.0);  // heading up
    c.vertical_fov = 0.8;
  } else {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    for (const planner::PlanRow& r : run.plan.rows)
      x0 = std::min(x0, r.x), x1 = std::max(x1, r.x), y0 = std::min(y0, r.y), y1 = std::max(y1, r.y);
    c.vertical_fov = 0.8;
    // Fit the route into the part of the frame above the overlay plots (the top 70%).
    const double half = 0.5 * std::max((x1 - x0) / aspect, (y1 - y0) / 0.70) * 1.08 + 10.0;
    c.target = Eigen::Vector3d(0.5 * (x0 + x1), 0.5 * (y0 + y1) - 0.30 * half, lowest_road(run));
    c.eye = c.target + Eigen::Vector3d(0, 0, half / std::tan(c.vertical_fov / 2.0));
    c.up = Eigen::Vector3d(0, 1, 0);
    c.far_plane = c.eye.z() * 2.0 + 100.0;
    c.near_plane = 0.25 * c.eye.z();  // depth precision for the road just above the ground
  }
  return c;
}

struct SceneRenderer::Impl {
  const RunData* run = nullptr;
  GLuint static_list = 0;
  vehicle::VehicleParams car;  // the car that was driven
  double wheel_width = 0.22;   // m, drawing only
};

SceneRenderer::SceneRenderer(const RunData& run) : impl_(std::make_unique<Impl>()) {
  impl_->car = run.vehicle;
  impl_->run = &run;
  impl_->static_list = glGenLists(1);
  glNewList(impl_->static_list, GL_COMPILE);
  draw_ground(run);
  if (run.world) {  // a trajectory's own lane is no road: draw the world's
    draw_lanes(run.world->lanes);
    draw_goal(run.world->goal);
  } else if (run.route) {
    draw_roundabouts(*run.route);
    if (run.route->scenario().lanes_drawn.empty())
      draw_road(*run.route);
    else
      draw_lanes(run.route->scenario().lanes_drawn);
  }
  draw_paths(run);
  glEndList();
}

SceneRenderer::~SceneRenderer() {
  if (impl_ && impl_->static_list) glDeleteLists(impl_->static_list, 1);
}

namespace {

// Viewport, clear, depth and lighting state, the camera's projection and view, the sun.
void set_up_frame(const Camera& camera, int width, int height) {
  glViewport(0, 0, width, height);
  glClearColor(0.63f, 0.76f, 0.90f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_LIGHTING);
  glEnable(GL_LIGHT0);
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  glEnable(GL_NORMALIZE);
  glShadeModel(GL_SMOOTH);
  glMatrixMode(GL_PROJECTION);
  load(camera.projection(double(width) / double(height)));
  glMatrixMode(GL_MODELVIEW);
  load(camera.view());
  const GLfloat light_dir[] = {0.35f, 0.45f, 1.0f, 0.0f}, ambient[] = {0.45f, 0.45f, 0.45f, 1.0f},
                diffuse[] = {0.65f, 0.65f, 0.62f, 1.0f};
  glLightfv(GL_LIGHT0, GL_POSITION, light_dir);  // in world coordinates: set after the view
  glLightfv(GL_LIGHT0, GL_AMBIENT, ambient);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
}

// Seen from far away (overview) the car is a few pixels: mark it with a disc.
void mark_far_car(const VehiclePose& pose, const Camera& camera) {
  const double distance = (camera.eye - pose.position).norm();
  if (distance > 300.0) {
    const double r = 0.012 * distance;
    glDisable(GL_LIGHTING);
    glColor3fv(SceneRenderer::body_colour);
    glBegin(GL_TRIANGLE_FAN);
    const double z = pose.position.z() + 0.1;
    glVertex3d(pose.position.x(), pose.position.y(), z);
    for (int i = 0; i <= 32; ++i)
      glVertex3d(pose.position.x() + r * std::cos(core::kTwoPi * i / 32),
                 pose.position.y() + r * std::sin(core::kTwoPi * i / 32), z);
    glEnd();
    glEnable(GL_LIGHTING);
  }
}

void draw_body(const VehiclePose& pose, const vehicle::VehicleParams& car) {
  // Vehicle body: a lower box and a cabin, posed by yaw, pitch and roll about the CoG.
  glPushMatrix();
  glTranslated(pose.position.x(), pose.position.y(), pose.position.z());
  glRotated(pose.heading * (1.0 / core::kDegree), 0, 0, 1);
  glRotated(pose.pitch * (1.0 / core::kDegree), 0, 1, 0);
  glRotated(pose.roll * (1.0 / core::kDegree), 1, 0, 0);
  glColor3fv(SceneRenderer::body_colour);
  glPushMatrix();
  const double body_centre = (car.cog_to_front - car.cog_to_rear()) / 2.0;  // m ahead of the CoG
  glTranslated(body_centre, 0.0, 0.22);  // body from 0.45 m above the road: the wheels show below it
  box(car.body_length, car.body_width, 0.70);
  glPopMatrix();
  // Glasshouse: raked windscreen (0.75 m) and rear window (0.35 m), so front and back differ from every camera.
  glColor3f(0.16f, 0.20f, 0.28f);
  {
    const double rear = body_centre - 0.26 - 0.5 * (car.body_length - 2.0), front = rear + car.body_length - 2.0;
    const double half = 0.5 * (car.body_width - 0.14), top_half = half - 0.12, z0 = 0.57, z1 = 1.07;
    hexahedron({Eigen::Vector3d{rear, -half, z0}, {front, -half, z0}, {front, half, z0}, {rear, half, z0}},
               {Eigen::Vector3d{rear + 0.35, -top_half, z1},
                {front - 0.75, -top_half, z1},
                {front - 0.75, top_half, z1},
                {rear + 0.35, top_half, z1}});
  }
  // Lights on the body's corners, reaching its top so the top camera sees them: head lamps at the front, tail lamps at
  // the back.
  const double nose = body_centre + 0.5 * car.body_length, tail = body_centre - 0.5 * car.body_length;
  for (double side : {-1.0, 1.0}) {
    const double y = side * (0.5 * car.body_width - 0.28);
    glColor3f(1.0f, 0.95f, 0.70f);
    glPushMatrix();
    glTranslated(nose - 0.06, y, 0.50);
    box(0.16, 0.42, 0.16);
    glPopMatrix();
    glColor3f(0.30f, 0.02f, 0.02f);
    glPushMatrix();
    glTranslated(tail + 0.05, y, 0.50);
    box(0.14, 0.38, 0.16);
    glPopMatrix();
  }
  glPopMatrix();
}

void draw_wheels(const VehiclePose& pose, const vehicle::VehicleParams& car, double wheel_width) {
  // Wheels from the log (steering and rolling included), or at nominal places.
  for (int i = 0; i < 4; ++i) {
    glPushMatrix();
    if (pose.has_wheels) {
      const Eigen::Vector3d& p = pose.wheel_position[static_cast<std::size_t>(i)];
      glTranslated(p.x(), p.y(), p.z());
      // Bullet's wheel frame: x forward, y along the axle (right), z up; a rotation matrix into GL.
      const Eigen::Matrix3d r = pose.wheel_orientation[static_cast<std::size_t>(i)].toRotationMatrix();
      Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
      m.topLeftCorner<3, 3>() = r;
      glMultMatrixd(m.data());
    } else {
      const double lx = i < 2 ? car.cog_to_front : -car.cog_to_rear(), ly = (i % 2 == 0 ? 0.5 : -0.5) * car.track_width;
      glTranslated(pose.position.x(), pose.position.y(), 0.0);
      glRotated(pose.heading * (1.0 / core::kDegree), 0, 0, 1);
      glTranslated(lx, ly, car.wheel_radius);
    }
    wheel(car.wheel_radius, wheel_width);
    glPopMatrix();
  }
}

// Other road users as recorded (CommonRoad obstacles): boxes where they are at t, on the road's surface.
void draw_boxes(const RunData& run, double t) {
  if (!run.route) return;
  std::vector<const scenarios::MovingBox*> boxes;
  for (const scenarios::MovingBox& b : run.route->scenario().boxes_drawn) boxes.push_back(&b);
  if (run.world)
    for (const scenarios::MovingBox& b : run.world->users) boxes.push_back(&b);
  for (const scenarios::MovingBox* each : boxes) {
    const scenarios::MovingBox& b = *each;
    const std::optional<scenarios::MovingBox::State> at = b.at(t);
    if (!at) continue;
    const double height = 1.5;  // m, drawing only
    glPushMatrix();
    glTranslated(at->x, at->y, height / 2.0);
    glRotated(at->heading * (1.0 / core::kDegree), 0, 0, 1);
    b.states.size() == 1 ? glColor3fv(SceneRenderer::static_box_colour) : glColor3fv(SceneRenderer::moving_box_colour);
    box(b.length, b.width, height);
    glPopMatrix();
  }
}

}  // namespace

void SceneRenderer::draw(const VehiclePose& pose, const Camera& camera, int width, int height, double t) const {
  set_up_frame(camera, width, height);
  glCallList(impl_->static_list);
  if (const planner::Plan* horizon = impl_->run->horizon_at(t)) draw_horizon(*impl_->run, *horizon, t, pose);
  mark_far_car(pose, camera);
  draw_body(pose, impl_->car);
  draw_wheels(pose, impl_->car, impl_->wheel_width);
  draw_boxes(*impl_->run, t);
  draw_planned_footprint(*impl_->run, t);
}

}  // namespace calmride::render
