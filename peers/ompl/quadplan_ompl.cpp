// quadplan_ompl: plans one quadplan problem with one of OMPL's control
// planners (KPIECE1, PDST, EST, RRT, SST) on the model of quadplan's SPEC,
// and prints one JSON line with the outcome; optionally writes the plan in
// quadplan's plan JSON (segments of start state, actuators, duration), so
// that `quadplan-cli check` can re-simulate it.
//
// The set-up (see README.md):
//   state      the 12 SPEC variables: position, roll/pitch/yaw, body
//              velocity, body rates; position within the problem's bounds,
//              |roll|, |pitch| <= 1.2 rad, |v| <= 4 m/s, |omega| <= 15 rad/s
//   control    four rotor commands in [0, actuator limit] (2 x hover unless
//              the problem says otherwise), held for 2 to 25 steps of 0.02 s
//   propagator classical RK4, one step of 0.02 s per propagation step
//   validity   the bounds and limits above, and the collision body (the
//              problem's: by default SPEC's box 2l x 2l x h turned with the
//              attitude; or its sphere) touching no box and no triangle of
//              the scene, at every propagation step
//   goal       a ball of 0.5 m around the goal position (any velocity and
//              attitude)
//   projection position, cells of 0.5 m (KPIECE1, PDST, EST)
//   stop       at the first exact solution or the time limit
//
// Usage: quadplan_ompl PROBLEM.json --planner NAME [--seed N]
//        [--time-limit S] [--plan-out PLAN.json]
//        quadplan_ompl PROBLEM.json --collision-test < STATES
// PROBLEM.json is `quadplan-cli export-json PROBLEM.toml`.

#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/goals/GoalRegion.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/control/planners/est/EST.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/pdst/PDST.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <boost/property_tree/json_parser.hpp>
#include <boost/property_tree/ptree.hpp>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace oc = ompl::control;
namespace pt = boost::property_tree;

using Vec3 = std::array<double, 3>;
using StateVec = std::array<double, 12>;

constexpr double STEP = 0.02;
constexpr unsigned MIN_STEPS = 2;
constexpr unsigned MAX_STEPS = 25;
constexpr double MAX_TILT = 1.2;
constexpr double MAX_SPEED = 4.0;
constexpr double MAX_RATE = 15.0;
constexpr double GOAL_RADIUS = 0.5;
constexpr double CELL = 0.5;

// ---------------------------------------------------------------- input

[[noreturn]] void fail(const std::string &what)
{
    throw std::runtime_error(what);
}

std::vector<double> numbers(const pt::ptree &node, const std::string &path, std::size_t count)
{
    std::vector<double> out;
    for (const auto &child : node.get_child(path))
        out.push_back(child.second.get_value<double>());
    if (count != 0 && out.size() != count)
        fail(path + ": " + std::to_string(out.size()) + " numbers, expected " + std::to_string(count));
    return out;
}

struct Box
{
    Vec3 min, max;
};

using Triangle = std::array<Vec3, 3>;

struct Problem
{
    std::string name;
    StateVec start{}, goal{};
    Box bounds{};
    double mass = 0, arm = 0, k1 = 0, k2 = 0, gravity = 0, hover = 0, limit = 0;
    Vec3 inertia{};
    bool sphere = false;
    double radius = 0;  // sphere body
    Vec3 half{};        // box body, half sides along body x, y, z
    std::vector<Box> boxes;
    std::vector<Triangle> triangles;
};

Vec3 vec3(const std::vector<double> &v)
{
    return {v[0], v[1], v[2]};
}

Problem load(const std::string &file)
{
    pt::ptree root;
    try
    {
        pt::read_json(file, root);
    }
    catch (const pt::json_parser_error &e)
    {
        fail(file + ": " + e.what());
    }
    try
    {
        Problem p;
        p.name = root.get<std::string>("name");
        auto s = numbers(root, "start", 12), g = numbers(root, "goal", 12);
        std::copy(s.begin(), s.end(), p.start.begin());
        std::copy(g.begin(), g.end(), p.goal.begin());
        p.bounds = {vec3(numbers(root, "bounds.min", 3)), vec3(numbers(root, "bounds.max", 3))};
        const auto &q = root.get_child("quadrotor");
        p.mass = q.get<double>("total_mass");
        p.arm = q.get<double>("arm_length");
        p.k1 = q.get<double>("k1");
        p.k2 = q.get<double>("k2");
        p.gravity = q.get<double>("gravity");
        p.hover = q.get<double>("hover_actuator");
        p.limit = q.get<double>("actuator_limit");
        p.inertia = vec3(numbers(q, "inertia", 3));
        if (auto r = q.get_optional<double>("collision.sphere"))
        {
            p.sphere = true;
            p.radius = *r;
        }
        else
        {
            auto sides = numbers(q, "collision.box", 3);
            p.half = {sides[0] / 2, sides[1] / 2, sides[2] / 2};
        }
        for (const auto &b : root.get_child("boxes"))
            p.boxes.push_back({vec3(numbers(b.second, "min", 3)), vec3(numbers(b.second, "max", 3))});
        for (const auto &t : root.get_child("triangles"))
        {
            Triangle tri;
            std::size_t i = 0;
            for (const auto &v : t.second)
            {
                if (i == 3)
                    fail("triangles: a triangle with more than 3 vertices");
                std::vector<double> xyz;
                for (const auto &c : v.second)
                    xyz.push_back(c.second.get_value<double>());
                if (xyz.size() != 3)
                    fail("triangles: a vertex without 3 coordinates");
                tri[i++] = vec3(xyz);
            }
            if (i != 3)
                fail("triangles: a triangle with fewer than 3 vertices");
            p.triangles.push_back(tri);
        }
        return p;
    }
    catch (const pt::ptree_error &e)
    {
        fail(file + ": " + e.what());
    }
}

// ---------------------------------------------------------------- model

// SPEC's model (the same formulas as crates/sim/src/model.rs).
struct Model
{
    double g, thrust, roll, pitch, yaw, gyro[3];

    explicit Model(const Problem &p)
    {
        const auto &j = p.inertia;
        g = p.gravity;
        thrust = p.k1 / p.mass;
        roll = p.arm * p.k1 / j[0];
        pitch = p.arm * p.k1 / j[1];
        yaw = p.k2 / j[2];
        gyro[0] = (j[1] - j[2]) / j[0];
        gyro[1] = (j[2] - j[0]) / j[1];
        gyro[2] = (j[0] - j[1]) / j[2];
    }

    void rhs(const double *x, const double *d, double *f) const
    {
        const double sf = std::sin(x[3]), cf = std::cos(x[3]);
        const double st = std::sin(x[4]), ct = std::cos(x[4]);
        const double sp = std::sin(x[5]), cp = std::cos(x[5]);
        const double u = x[6], v = x[7], w = x[8], p = x[9], q = x[10], r = x[11];
        const double sec = 1.0 / ct, tt = st * sec;
        const double R[3][3] = {{cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf},
                                {sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf},
                                {-st, ct * sf, ct * cf}};
        const double e = sf * q + cf * r, o = cf * q - sf * r;
        for (int i = 0; i < 3; ++i)
            f[i] = R[i][0] * u + R[i][1] * v + R[i][2] * w;
        f[3] = p + e * tt;
        f[4] = o;
        f[5] = e * sec;
        f[6] = r * v - q * w + g * st;
        f[7] = p * w - r * u - g * ct * sf;
        f[8] = q * u - p * v - g * ct * cf + thrust * (d[0] + d[1] + d[2] + d[3]);
        f[9] = roll * (d[3] - d[1]) + gyro[0] * q * r;
        f[10] = pitch * (d[2] - d[0]) + gyro[1] * r * p;
        f[11] = yaw * (d[0] - d[1] + d[2] - d[3]) + gyro[2] * p * q;
    }

    // One classical RK4 step of length h.
    void rk4(const double *x, const double *d, double h, double *out) const
    {
        double k1[12], k2[12], k3[12], k4[12], y[12];
        rhs(x, d, k1);
        for (int i = 0; i < 12; ++i)
            y[i] = x[i] + 0.5 * h * k1[i];
        rhs(y, d, k2);
        for (int i = 0; i < 12; ++i)
            y[i] = x[i] + 0.5 * h * k2[i];
        rhs(y, d, k3);
        for (int i = 0; i < 12; ++i)
            y[i] = x[i] + h * k3[i];
        rhs(y, d, k4);
        for (int i = 0; i < 12; ++i)
            out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
};

// ---------------------------------------------------------------- collision

double dot(const Vec3 &a, const Vec3 &b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

Vec3 sub(const Vec3 &a, const Vec3 &b)
{
    return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

Vec3 cross(const Vec3 &a, const Vec3 &b)
{
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// The body in world: centre, axes (columns of world_from_body), half sides.
struct Body
{
    Vec3 c;
    Vec3 axis[3];
    Vec3 half;
};

Body body_at(const Problem &p, const double *x)
{
    const double sf = std::sin(x[3]), cf = std::cos(x[3]);
    const double st = std::sin(x[4]), ct = std::cos(x[4]);
    const double sp = std::sin(x[5]), cp = std::cos(x[5]);
    Body b;
    b.c = {x[0], x[1], x[2]};
    b.axis[0] = {cp * ct, sp * ct, -st};
    b.axis[1] = {cp * st * sf - sp * cf, sp * st * sf + cp * cf, ct * sf};
    b.axis[2] = {cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf};
    b.half = p.half;
    return b;
}

// Radius of the body's projection on axis l.
double body_radius(const Body &b, const Vec3 &l)
{
    return b.half[0] * std::fabs(dot(b.axis[0], l)) + b.half[1] * std::fabs(dot(b.axis[1], l)) +
           b.half[2] * std::fabs(dot(b.axis[2], l));
}

// Separating-axis test of the turned box against an axis-aligned box
// (touching counts as overlap, as in quadplan's scene).
bool box_overlaps_box(const Body &b, const Box &box)
{
    const Vec3 centre = {(box.min[0] + box.max[0]) / 2, (box.min[1] + box.max[1]) / 2,
                         (box.min[2] + box.max[2]) / 2};
    const Vec3 half = {(box.max[0] - box.min[0]) / 2, (box.max[1] - box.min[1]) / 2,
                       (box.max[2] - box.min[2]) / 2};
    const Vec3 t = sub(centre, b.c);
    const Vec3 world[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    auto separated = [&](const Vec3 &l) {
        if (dot(l, l) < 1e-18)
            return false;
        const double ra = half[0] * std::fabs(l[0]) + half[1] * std::fabs(l[1]) + half[2] * std::fabs(l[2]);
        return std::fabs(dot(t, l)) > ra + body_radius(b, l);
    };
    for (const auto &l : world)
        if (separated(l))
            return false;
    for (const auto &l : b.axis)
        if (separated(l))
            return false;
    for (const auto &a : world)
        for (const auto &c : b.axis)
            if (separated(cross(a, c)))
                return false;
    return true;
}

// Separating-axis test of the turned box against a triangle.
bool box_overlaps_triangle(const Body &b, const Triangle &tri)
{
    const Vec3 v[3] = {sub(tri[0], b.c), sub(tri[1], b.c), sub(tri[2], b.c)};
    const Vec3 e[3] = {sub(v[1], v[0]), sub(v[2], v[1]), sub(v[0], v[2])};
    auto separated = [&](const Vec3 &l) {
        if (dot(l, l) < 1e-18)
            return false;
        const double p0 = dot(v[0], l), p1 = dot(v[1], l), p2 = dot(v[2], l);
        const double lo = std::min({p0, p1, p2}), hi = std::max({p0, p1, p2});
        const double r = body_radius(b, l);
        return lo > r || hi < -r;
    };
    if (separated(cross(e[0], e[1])))
        return false;
    for (const auto &a : b.axis)
        if (separated(a))
            return false;
    for (const auto &a : b.axis)
        for (const auto &edge : e)
            if (separated(cross(a, edge)))
                return false;
    return true;
}

// Closest point of a triangle to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closest_on_triangle(const Vec3 &p, const Triangle &t)
{
    const Vec3 &a = t[0], &b = t[1], &c = t[2];
    auto at = [&](const Vec3 &o, const Vec3 &d, double s) {
        return Vec3{o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]};
    };
    const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0)
        return a;
    const Vec3 bp = sub(p, b);
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3)
        return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0)
        return at(a, ab, d1 / (d1 - d3));
    const Vec3 cp = sub(p, c);
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6)
        return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0)
        return at(a, ac, d2 / (d2 - d6));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return at(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)));
    const double denom = 1.0 / (va + vb + vc);
    const double s = vb * denom, w = vc * denom;
    return {a[0] + ab[0] * s + ac[0] * w, a[1] + ab[1] * s + ac[1] * w, a[2] + ab[2] * s + ac[2] * w};
}

bool collides(const Problem &p, const double *x)
{
    if (p.sphere)
    {
        const Vec3 c = {x[0], x[1], x[2]};
        const double r2 = p.radius * p.radius;
        for (const auto &box : p.boxes)
        {
            double d2 = 0;
            for (int i = 0; i < 3; ++i)
            {
                const double q = std::min(std::max(c[i], box.min[i]), box.max[i]);
                d2 += (c[i] - q) * (c[i] - q);
            }
            if (d2 <= r2)
                return true;
        }
        for (const auto &t : p.triangles)
        {
            const Vec3 d = sub(c, closest_on_triangle(c, t));
            if (dot(d, d) <= r2)
                return true;
        }
        return false;
    }
    const Body b = body_at(p, x);
    const double reach = std::sqrt(dot(b.half, b.half));
    for (const auto &box : p.boxes)
    {
        // Cheap rejection by the bounding sphere first.
        double d2 = 0;
        for (int i = 0; i < 3; ++i)
        {
            const double q = std::min(std::max(b.c[i], box.min[i]), box.max[i]);
            d2 += (b.c[i] - q) * (b.c[i] - q);
        }
        if (d2 <= reach * reach && box_overlaps_box(b, box))
            return true;
    }
    for (const auto &t : p.triangles)
    {
        const Vec3 d = sub(b.c, closest_on_triangle(b.c, t));
        if (dot(d, d) <= reach * reach && box_overlaps_triangle(b, t))
            return true;
    }
    return false;
}

// ---------------------------------------------------------------- OMPL

class Propagator : public oc::StatePropagator
{
public:
    Propagator(const oc::SpaceInformationPtr &si, const Model &m) : oc::StatePropagator(si), model_(m)
    {
    }

    void propagate(const ob::State *state, const oc::Control *control, double duration,
                   ob::State *result) const override
    {
        const double *x = state->as<ob::RealVectorStateSpace::StateType>()->values;
        const double *d = control->as<oc::RealVectorControlSpace::ControlType>()->values;
        double *out = result->as<ob::RealVectorStateSpace::StateType>()->values;
        double tmp[12];
        model_.rk4(x, d, duration, tmp);
        std::copy(tmp, tmp + 12, out);
        steps_.fetch_add(1, std::memory_order_relaxed);
    }

    // Propagation steps (of 0.02 s) taken so far.
    unsigned long long steps() const
    {
        return steps_.load();
    }

private:
    Model model_;
    mutable std::atomic<unsigned long long> steps_{0};
};

// Peak resident memory of this process (VmHWM), MiB; negative if unknown.
double peak_memory_mib()
{
    std::ifstream f("/proc/self/status");
    std::string key;
    while (f >> key)
    {
        if (key == "VmHWM:")
        {
            double kib = -1;
            f >> kib;
            return kib / 1024.0;
        }
        std::getline(f, key);
    }
    return -1;
}

class PositionGoal : public ob::GoalRegion
{
public:
    PositionGoal(const ob::SpaceInformationPtr &si, const Vec3 &goal) : ob::GoalRegion(si), goal_(goal)
    {
        setThreshold(GOAL_RADIUS);
    }

    double distanceGoal(const ob::State *s) const override
    {
        const double *x = s->as<ob::RealVectorStateSpace::StateType>()->values;
        return std::sqrt((x[0] - goal_[0]) * (x[0] - goal_[0]) + (x[1] - goal_[1]) * (x[1] - goal_[1]) +
                         (x[2] - goal_[2]) * (x[2] - goal_[2]));
    }

private:
    Vec3 goal_;
};

class PositionProjection : public ob::ProjectionEvaluator
{
public:
    explicit PositionProjection(const ob::StateSpace *space) : ob::ProjectionEvaluator(space)
    {
    }

    unsigned int getDimension() const override
    {
        return 3;
    }

    void defaultCellSizes() override
    {
        cellSizes_ = {CELL, CELL, CELL};
    }

    void project(const ob::State *s, Eigen::Ref<Eigen::VectorXd> out) const override
    {
        const double *x = s->as<ob::RealVectorStateSpace::StateType>()->values;
        out[0] = x[0];
        out[1] = x[1];
        out[2] = x[2];
    }
};

std::string json_numbers(const double *v, int n)
{
    std::ostringstream o;
    o << std::setprecision(17) << "[";
    for (int i = 0; i < n; ++i)
        o << (i ? ", " : "") << v[i];
    o << "]";
    return o.str();
}

std::string json_string(const std::string &s)
{
    std::string out = "\"";
    for (char c : s)
    {
        if (c == '"' || c == '\\')
            out += '\\';
        out += c;
    }
    return out + "\"";
}

int run(int argc, char **argv)
{
    std::string problem_file, planner_name, plan_out;
    unsigned long seed = 0;
    double time_limit = 5.0;
    bool collision_test = false;
    for (int i = 1; i < argc; ++i)
    {
        const std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc)
                fail(a + " needs a value");
            return argv[++i];
        };
        if (a == "--planner")
            planner_name = value();
        else if (a == "--seed")
            seed = std::stoul(value());
        else if (a == "--time-limit")
            time_limit = std::stod(value());
        else if (a == "--plan-out")
            plan_out = value();
        else if (a == "--collision-test")
            collision_test = true;
        else if (!a.empty() && a[0] == '-')
            fail("unknown option " + a);
        else if (problem_file.empty())
            problem_file = a;
        else
            fail("more than one problem file: " + a);
    }
    if (collision_test && !problem_file.empty())
    {
        // Reads states (12 numbers a line) from stdin, prints 1 for a body
        // that touches an obstacle, else 0 (for testing the geometry).
        const Problem p = load(problem_file);
        std::string text;
        while (std::getline(std::cin, text))
        {
            std::istringstream in(text);
            double x[12];
            for (double &v : x)
                if (!(in >> v))
                    fail("--collision-test: a line without 12 numbers: " + text);
            std::cout << (collides(p, x) ? 1 : 0) << "\n";
        }
        return 0;
    }
    if (problem_file.empty() || planner_name.empty())
        fail("usage: quadplan_ompl PROBLEM.json --planner kpiece1|pdst|est|rrt|sst [--seed N] "
             "[--time-limit S] [--plan-out PLAN.json]");
    if (!(time_limit > 0))
        fail("--time-limit must be > 0");

    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    // Before any OMPL object draws a random number; OMPL refuses seed 0
    // (it would take 1), so seed N is OMPL's N + 1.
    ompl::RNG::setSeed(seed + 1);

    const Problem p = load(problem_file);
    const Model model(p);

    auto space = std::make_shared<ob::RealVectorStateSpace>(12);
    ob::RealVectorBounds sb(12);
    for (int i = 0; i < 3; ++i)
    {
        sb.setLow(i, p.bounds.min[i]);
        sb.setHigh(i, p.bounds.max[i]);
    }
    sb.setLow(3, -MAX_TILT);
    sb.setHigh(3, MAX_TILT);
    sb.setLow(4, -MAX_TILT);
    sb.setHigh(4, MAX_TILT);
    // Yaw is free; the bound only keeps samples (and the metric) sensible.
    const double yaw_reach = 2 * M_PI + std::max(std::fabs(p.start[5]), std::fabs(p.goal[5]));
    sb.setLow(5, -yaw_reach);
    sb.setHigh(5, yaw_reach);
    for (int i = 6; i < 9; ++i)
    {
        sb.setLow(i, -MAX_SPEED);
        sb.setHigh(i, MAX_SPEED);
    }
    for (int i = 9; i < 12; ++i)
    {
        sb.setLow(i, -MAX_RATE);
        sb.setHigh(i, MAX_RATE);
    }
    space->setBounds(sb);
    space->registerDefaultProjection(std::make_shared<PositionProjection>(space.get()));

    auto cspace = std::make_shared<oc::RealVectorControlSpace>(space, 4);
    ob::RealVectorBounds cb(4);
    cb.setLow(0.0);
    cb.setHigh(p.limit);
    cspace->setBounds(cb);

    oc::SimpleSetup ss(cspace);
    auto si = ss.getSpaceInformation();
    si->setPropagationStepSize(STEP);
    si->setMinMaxControlDuration(MIN_STEPS, MAX_STEPS);
    auto propagator = std::make_shared<Propagator>(si, model);
    ss.setStatePropagator(propagator);
    const ob::SpaceInformation *raw = si.get();
    ss.setStateValidityChecker([raw, &p](const ob::State *s) {
        if (!raw->satisfiesBounds(s))
            return false;
        const double *x = s->as<ob::RealVectorStateSpace::StateType>()->values;
        if (std::fabs(x[3]) > MAX_TILT || std::fabs(x[4]) > MAX_TILT)
            return false;
        if (x[6] * x[6] + x[7] * x[7] + x[8] * x[8] > MAX_SPEED * MAX_SPEED)
            return false;
        if (x[9] * x[9] + x[10] * x[10] + x[11] * x[11] > MAX_RATE * MAX_RATE)
            return false;
        return !collides(p, x);
    });

    ob::ScopedState<> start(space), goal(space);
    for (int i = 0; i < 12; ++i)
    {
        start[i] = p.start[i];
        goal[i] = p.goal[i];
    }
    ss.setStartState(start);
    ss.setGoal(std::make_shared<PositionGoal>(si, Vec3{p.goal[0], p.goal[1], p.goal[2]}));
    // Any solution is good enough: SST stops at its first one too.
    auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
    objective->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
    ss.getProblemDefinition()->setOptimizationObjective(objective);

    ob::PlannerPtr planner;
    if (planner_name == "kpiece1")
        planner = std::make_shared<oc::KPIECE1>(si);
    else if (planner_name == "pdst")
        planner = std::make_shared<oc::PDST>(si);
    else if (planner_name == "est")
        planner = std::make_shared<oc::EST>(si);
    else if (planner_name == "rrt")
        planner = std::make_shared<oc::RRT>(si);
    else if (planner_name == "sst")
        planner = std::make_shared<oc::SST>(si);
    else
        fail("unknown planner " + planner_name + " (kpiece1, pdst, est, rrt, sst)");
    ss.setPlanner(planner);

    const bool start_valid = si->isValid(start.get());
    ss.setup();
    const auto t0 = std::chrono::steady_clock::now();
    const ob::PlannerStatus status =
        start_valid ? ss.solve(time_limit) : ob::PlannerStatus(ob::PlannerStatus::INVALID_START);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    std::string kind;
    if (status == ob::PlannerStatus::EXACT_SOLUTION)
        kind = "exact";
    else if (status == ob::PlannerStatus::APPROXIMATE_SOLUTION)
        kind = "approximate";
    else if (status == ob::PlannerStatus::INVALID_START)
        kind = "invalid start";
    else
        kind = "timeout";

    std::ostringstream line;
    line << std::setprecision(17) << "{\"planner\": " << json_string("ompl-" + planner_name)
         << ", \"problem\": " << json_string(p.name) << ", \"seed\": " << seed
         << ", \"status\": " << json_string(kind) << ", \"time\": " << secs
         << ", \"propagation_steps\": " << propagator->steps() << ", \"peak_memory_mib\": " << peak_memory_mib();
    if (ss.haveSolutionPath())
    {
        oc::PathControl &path = ss.getSolutionPath();
        const double *last = path.getStates().back()->as<ob::RealVectorStateSpace::StateType>()->values;
        const double dist = std::sqrt((last[0] - p.goal[0]) * (last[0] - p.goal[0]) +
                                      (last[1] - p.goal[1]) * (last[1] - p.goal[1]) +
                                      (last[2] - p.goal[2]) * (last[2] - p.goal[2]));
        line << ", \"segments\": " << path.getControlCount() << ", \"duration\": " << path.length()
             << ", \"goal_position_distance\": " << dist;
        if (!plan_out.empty())
        {
            std::ofstream f(plan_out);
            if (!f)
                fail(plan_out + ": cannot write");
            f << std::setprecision(17) << "{\"planner\": " << json_string("ompl-" + planner_name)
              << ", \"seed\": " << seed << ", \"segments\": [\n";
            for (std::size_t i = 0; i < path.getControlCount(); ++i)
            {
                const double *x = path.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
                const double *d = path.getControl(i)->as<oc::RealVectorControlSpace::ControlType>()->values;
                f << (i ? ",\n" : "") << "  {\"start\": " << json_numbers(x, 12)
                  << ", \"actuators\": " << json_numbers(d, 4)
                  << ", \"duration\": " << path.getControlDuration(i) << "}";
            }
            f << "\n]}\n";
        }
    }
    line << "}";
    std::cout << line.str() << std::endl;
    return 0;
}

int main(int argc, char **argv)
{
    try
    {
        return run(argc, argv);
    }
    catch (const std::exception &e)
    {
        std::cerr << "quadplan_ompl: " << e.what() << std::endl;
        return 2;
    }
}
