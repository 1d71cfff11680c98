//! The eight moving links as rapier2d rigid bodies, their eleven pivots as impulse joints, and
//! the table contacts under E and F as velocity-motor joints to ground.
//!
//! Everything rapier stays in this file: SI units (m, kg, s) and glam types inside, plain
//! `f64` millimetres and radians at its edge. The five-bar and the pantograph form closed
//! loops, which multibody joints cannot express, so every pivot is an impulse joint.

use core::f64::consts::PI;

use nurse_kinematics::{Geometry, JointAngles, Point, Pose};
use rapier2d::prelude::{
    GenericJointBuilder, ImpulseJointHandle, JointAxesMask, JointAxis, MassProperties,
    PhysicsWorld, Pose2, RevoluteJointBuilder, RigidBodyBuilder, RigidBodyHandle, Vec2,
};

use crate::axis::Axis;
use crate::error::SimError;
use crate::structure::BarSection;

/// Solver settings for the linkage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParams {
    /// Solver substeps per physics step (rapier's `num_solver_iterations`).
    pub iterations: usize,
    /// Constraint-solver passes within each substep (rapier's `num_internal_pgs_iterations`).
    /// Passes are cheaper than substeps; measured on a brisk figure eight at 1 kHz (largest
    /// pivot gap, F error against forward kinematics): 4 x 1 gives 0.011 mm and 0.17 mm,
    /// 4 x 4 0.0025 and 0.038, 4 x 6 0.0017 and 0.024, 8 x 2 0.0015 and 0.020.
    pub passes_per_iteration: usize,
}

impl Default for SolverParams {
    fn default() -> Self {
        Self {
            iterations: 4,
            passes_per_iteration: 6,
        }
    }
}

/// The moving links, in the order of [`Linkage::links`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Link {
    L1,
    L4,
    L2,
    L3,
    L6,
    L8,
    L7,
    L9,
}

impl Link {
    const ALL: [Link; 8] = [
        Link::L1,
        Link::L4,
        Link::L2,
        Link::L3,
        Link::L6,
        Link::L8,
        Link::L7,
        Link::L9,
    ];

    /// The bar's two end pivots: the body's axis runs from the first to the second.
    fn ends(self, p: &Pose) -> (Point, Point) {
        match self {
            Link::L1 => (p.o, p.p1),
            Link::L4 => (p.o, p.p2),
            Link::L2 => (p.p1, p.e),
            Link::L3 => (p.p2, p.e),
            Link::L6 => (p.a, p.c),
            Link::L8 => (p.b, p.e),
            Link::L7 => (p.e, p.d),
            Link::L9 => (p.c, p.f),
        }
    }
}

/// One end of a pivot: the ground, or a link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Member {
    Ground,
    Link(Link),
}

/// The eleven pivots: (name, first member, second member, where). The four links that meet
/// at E are all pinned to L2.
const PIVOTS: [(&str, Member, Member, PivotAt); 11] = [
    ("O-L1", Member::Ground, Member::Link(Link::L1), PivotAt::O),
    ("O-L4", Member::Ground, Member::Link(Link::L4), PivotAt::O),
    (
        "P1",
        Member::Link(Link::L1),
        Member::Link(Link::L2),
        PivotAt::P1,
    ),
    (
        "P2",
        Member::Link(Link::L4),
        Member::Link(Link::L3),
        PivotAt::P2,
    ),
    (
        "E-L3",
        Member::Link(Link::L2),
        Member::Link(Link::L3),
        PivotAt::E,
    ),
    (
        "E-L8",
        Member::Link(Link::L2),
        Member::Link(Link::L8),
        PivotAt::E,
    ),
    (
        "E-L7",
        Member::Link(Link::L2),
        Member::Link(Link::L7),
        PivotAt::E,
    ),
    ("A", Member::Ground, Member::Link(Link::L6), PivotAt::A),
    (
        "B",
        Member::Link(Link::L6),
        Member::Link(Link::L8),
        PivotAt::B,
    ),
    (
        "C",
        Member::Link(Link::L6),
        Member::Link(Link::L9),
        PivotAt::C,
    ),
    (
        "D",
        Member::Link(Link::L7),
        Member::Link(Link::L9),
        PivotAt::D,
    ),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PivotAt {
    O,
    P1,
    P2,
    E,
    A,
    B,
    C,
    D,
}

impl PivotAt {
    fn point(self, p: &Pose) -> Point {
        match self {
            PivotAt::O => p.o,
            PivotAt::P1 => p.p1,
            PivotAt::P2 => p.p2,
            PivotAt::E => p.e,
            PivotAt::A => p.a,
            PivotAt::B => p.b,
            PivotAt::C => p.c,
            PivotAt::D => p.d,
        }
    }
}

/// The two points that roll on the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum TablePoint {
    /// The five-bar's tracing point, carried on L2.
    E,
    /// The end-effector, carried on L9.
    F,
}

/// A pivot as built, for measuring its gap.
#[derive(Debug, Clone, Copy)]
struct Pivot {
    name: &'static str,
    body1: RigidBodyHandle,
    body2: RigidBodyHandle,
    local1: Vec2,
    local2: Vec2,
}

/// A table contact: a joint to ground with no locked axis and two velocity motors (target
/// speed zero) whose force limit is the friction force. The solver then handles sticking
/// (any force up to the limit) and sliding (the limit, against the motion) implicitly, which
/// an explicit force law with a 0.1 mm/s stiction band could not do stably at 1 kHz.
#[derive(Debug, Clone, Copy)]
struct ContactJoint {
    handle: ImpulseJointHandle,
    body: RigidBodyHandle,
    local: Vec2,
}

/// Damping factor of the friction motors: high enough that, within the force limit, they
/// stop the contact point's velocity in one step.
const FRICTION_MOTOR_DAMPING: f32 = 1.0e6;

/// Where the largest pivot gap is, and how large it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosureGap {
    /// The pivot with the largest gap, for example `"E-L7"` or `"D"`.
    pub pivot: &'static str,
    /// Distance between the two bodies' copies of that pivot, mm.
    pub gap_mm: f64,
}

/// The rapier world of the linkage.
pub(crate) struct Linkage {
    world: PhysicsWorld,
    links: [RigidBodyHandle; 8],
    rotors: [Option<RigidBodyHandle>; 2],
    pivots: Vec<Pivot>,
    contacts: [ContactJoint; 2],
    /// Unwrapped angles of L1 and L4 (and of the rotors when there are rotor bodies), rad.
    unwrapped_link_rad: [Unwrapped; 2],
    unwrapped_rotor_rad: [Unwrapped; 2],
    /// Rates of the links and rotors over the last step, rad/s, and the velocities of E and F,
    /// m/s: differences of positions. The bodies' own velocities are not used, because under
    /// a steady load they keep a part the position correction cancels (a link held still by
    /// its motor can report 0.03 rad/s).
    link_rate_rad_s: [f64; 2],
    rotor_rate_rad_s: [f64; 2],
    point_velocity_m_s: [Vec2; 2],
    dt_s: f64,
}

/// Per-axis options for the proximal link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ProximalDrive {
    /// The rotor is rigidly geared to the link: its reflected inertia is added to the link.
    Rigid {
        /// Reflected rotor inertia at the output, kg m^2.
        reflected_inertia_kg_m2: f64,
    },
    /// The rotor is its own body, pinned to the link at O with a free play of `backlash_rad`
    /// (centred), so the link only feels its torque at either end of the play.
    Backlash {
        /// Reflected rotor inertia at the output, kg m^2.
        reflected_inertia_kg_m2: f64,
        /// Total play at the output, rad.
        backlash_rad: f64,
    },
}

impl Linkage {
    /// Builds the linkage in the pose of motor angles `q0`.
    pub(crate) fn new(
        geometry: &Geometry,
        section: &BarSection,
        q0: JointAngles,
        drives: [ProximalDrive; 2],
        payload_at_f_kg: f64,
        dt_s: f64,
        solver: SolverParams,
    ) -> Result<Self, SimError> {
        let pose = geometry.forward(q0)?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vec2::ZERO;
        world.integration_parameters.dt = dt_s as f32;
        world.integration_parameters.num_solver_iterations = solver.iterations.max(1);
        world.integration_parameters.warmstart_joints = true;
        world.integration_parameters.num_internal_pgs_iterations =
            solver.passes_per_iteration.max(1);

        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let links = Link::ALL.map(|link| {
            let (start, end) = link.ends(&pose);
            let length_mm = start.distance(end);
            let bar = section.bar(length_mm);
            let extra = match (link, drives) {
                (Link::L1, [d, _]) | (Link::L4, [_, d]) => match d {
                    ProximalDrive::Rigid {
                        reflected_inertia_kg_m2,
                    } => reflected_inertia_kg_m2,
                    ProximalDrive::Backlash { .. } => 0.0,
                },
                _ => 0.0,
            };
            let mid = (start + end) * 0.5;
            // L9 ends at F: a payload there is a point mass at the bar's far end, which moves
            // the body's centre of mass along its axis and adds to its inertia about it.
            let payload_kg = if link == Link::L9 {
                payload_at_f_kg
            } else {
                0.0
            };
            let mass_kg = bar.mass_kg + payload_kg;
            let half_m = length_mm * 0.5e-3;
            let com_m = payload_kg * half_m / mass_kg;
            let inertia_kg_m2 = bar.inertia_kg_m2
                + extra
                + bar.mass_kg * com_m * com_m
                + payload_kg * (half_m - com_m) * (half_m - com_m);
            let body = RigidBodyBuilder::dynamic()
                .pose(Pose2::new(to_m(mid), (end - start).angle_rad() as f32))
                .additional_mass_properties(MassProperties::new(
                    Vec2::new(com_m as f32, 0.0),
                    mass_kg as f32,
                    inertia_kg_m2 as f32,
                ))
                .can_sleep(false);
            world.insert_body(body)
        });
        let handle_of = |m: Member| match m {
            Member::Ground => ground,
            Member::Link(l) => links[Link::ALL.iter().position(|x| *x == l).unwrap_or(0)],
        };

        let mut pivots = Vec::with_capacity(PIVOTS.len() + 2);
        for (name, m1, m2, at) in PIVOTS {
            let (b1, b2) = (handle_of(m1), handle_of(m2));
            let p = to_m(at.point(&pose));
            let local1 = world.bodies[b1].position().inverse_transform_point(p);
            let local2 = world.bodies[b2].position().inverse_transform_point(p);
            let joint = RevoluteJointBuilder::new()
                .local_anchor1(local1)
                .local_anchor2(local2)
                .contacts_enabled(false);
            world.insert_impulse_joint(b1, b2, joint);
            pivots.push(Pivot {
                name,
                body1: b1,
                body2: b2,
                local1,
                local2,
            });
        }

        let mut rotors = [None, None];
        for (i, drive) in drives.iter().enumerate() {
            if let ProximalDrive::Backlash {
                reflected_inertia_kg_m2,
                backlash_rad,
            } = *drive
            {
                let link = links[i];
                let angle = world.bodies[link].rotation().angle();
                let rotor = world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .pose(Pose2::new(Vec2::ZERO, angle))
                        .additional_mass_properties(MassProperties::new(
                            Vec2::ZERO,
                            ROTOR_MASS_KG,
                            reflected_inertia_kg_m2 as f32,
                        ))
                        .can_sleep(false),
                );
                let local_link = world.bodies[link]
                    .position()
                    .inverse_transform_point(Vec2::ZERO);
                let half = (backlash_rad * 0.5) as f32;
                let joint = RevoluteJointBuilder::new()
                    .local_anchor1(local_link)
                    .local_anchor2(Vec2::ZERO)
                    .limits([-half, half])
                    .contacts_enabled(false);
                world.insert_impulse_joint(link, rotor, joint);
                pivots.push(Pivot {
                    name: if i == 0 { "rotor 1" } else { "rotor 2" },
                    body1: link,
                    body2: rotor,
                    local1: local_link,
                    local2: Vec2::ZERO,
                });
                rotors[i] = Some(rotor);
            }
        }

        let l2 = links[2];
        let l9 = links[7];
        let contacts = [(l2, pose.e), (l9, pose.f)].map(|(body, at)| {
            let local = world.bodies[body]
                .position()
                .inverse_transform_point(to_m(at));
            let joint = GenericJointBuilder::new(JointAxesMask::empty())
                .local_anchor1(to_m(at))
                .local_anchor2(local)
                .motor_velocity(JointAxis::LinX, 0.0, FRICTION_MOTOR_DAMPING)
                .motor_velocity(JointAxis::LinY, 0.0, FRICTION_MOTOR_DAMPING)
                .motor_max_force(JointAxis::LinX, 0.0)
                .motor_max_force(JointAxis::LinY, 0.0)
                .contacts_enabled(false);
            let handle = world.insert_impulse_joint(ground, body, joint);
            ContactJoint {
                handle,
                body,
                local,
            }
        });

        let link_angle = |i: usize| f64::from(world.bodies[links[i]].rotation().angle());
        let unwrapped_link_rad = [
            Unwrapped::new(link_angle(0), q0.theta1_rad),
            Unwrapped::new(link_angle(1), q0.theta2_rad),
        ];
        let unwrapped_rotor_rad = unwrapped_link_rad;
        Ok(Self {
            link_rate_rad_s: [0.0; 2],
            rotor_rate_rad_s: [0.0; 2],
            point_velocity_m_s: [Vec2::ZERO; 2],
            dt_s,
            world,
            links,
            rotors,
            pivots,
            contacts,
            unwrapped_link_rad,
            unwrapped_rotor_rad,
        })
    }

    /// Clears the forces and torques of the previous step (rapier keeps them otherwise).
    pub(crate) fn reset_forces(&mut self) {
        for (_, body) in self.world.bodies.iter_mut() {
            body.reset_forces(false);
            body.reset_torques(false);
        }
    }

    /// Adds the drive torque of `axis` for this step: on the rotor body if there is one (the
    /// backlash model), else on the proximal link. N m, counter-clockwise positive.
    pub(crate) fn add_drive_torque(&mut self, axis: Axis, torque_nm: f64) {
        let i = axis.index();
        let body = self.rotors[i].unwrap_or(self.links[i]);
        self.world.bodies[body].add_torque(torque_nm as f32, false);
    }

    /// Adds a force in the table plane at E or F for this step, N.
    pub(crate) fn add_force(&mut self, at: TablePoint, force_n: Point) {
        let contact = self.contacts[at as usize];
        let body = &mut self.world.bodies[contact.body];
        let point = body.position().transform_point(contact.local);
        body.add_force_at_point(
            Vec2::new(force_n.x_mm as f32, force_n.y_mm as f32),
            point,
            false,
        );
    }

    /// Sets the friction at E or F for the next step: at most `max_force_n`. Sliding along
    /// `slide_angle_rad` (the direction of travel), only along it, so the wheel feels exactly
    /// the friction force against its motion and nothing across it; at rest (`None`) in every
    /// direction, so it sticks until pushed harder than `max_force_n` (the limit then applies
    /// per axis, a square rather than a circle: up to 41 % more along the diagonals).
    pub(crate) fn set_friction(
        &mut self,
        at: TablePoint,
        max_force_n: f64,
        slide_angle_rad: Option<f64>,
    ) {
        let contact = self.contacts[at as usize];
        let point = self.world.bodies[contact.body]
            .position()
            .transform_point(contact.local);
        if let Some(joint) = self.world.impulse_joints.get_mut(contact.handle, false) {
            let data = &mut joint.data;
            let across_n = if slide_angle_rad.is_some() {
                0.0
            } else {
                max_force_n
            };
            let angle = slide_angle_rad.unwrap_or(0.0);
            data.set_local_frame1(Pose2::new(point, angle as f32));
            data.set_motor_max_force(JointAxis::LinX, max_force_n as f32);
            data.set_motor_max_force(JointAxis::LinY, across_n as f32);
        }
    }

    /// The friction force the table put on E or F in the last step, N (from the solver's
    /// impulses, which rapier reports per solver substep).
    pub(crate) fn friction_force(&self, at: TablePoint, dt_s: f64) -> Point {
        let contact = self.contacts[at as usize];
        let Some(joint) = self.world.impulse_joints.get(contact.handle) else {
            return Point::ORIGIN;
        };
        let scale = self.world.integration_parameters.num_solver_iterations as f64 / dt_s;
        let frame = joint.data.local_frame1;
        let motors = &joint.data.motors;
        let local = Vec2::new(
            motors[JointAxis::LinX as usize].impulse,
            motors[JointAxis::LinY as usize].impulse,
        );
        // The impulse acts on body 1 (ground) in frame 1; the link feels the opposite.
        let world = frame.rotation * local;
        Point::new(-f64::from(world.x) * scale, -f64::from(world.y) * scale)
    }

    /// One physics step.
    pub(crate) fn step(&mut self) {
        let before = [TablePoint::E, TablePoint::F].map(|at| self.world_point(at));
        self.world.step();
        for (i, at) in [TablePoint::E, TablePoint::F].into_iter().enumerate() {
            self.point_velocity_m_s[i] = (self.world_point(at) - before[i]) / self.dt_s as f32;
        }
        for i in 0..2 {
            let (link_before, rotor_before) = (
                self.unwrapped_link_rad[i].value_rad,
                self.unwrapped_rotor_rad[i].value_rad,
            );
            let link = f64::from(self.world.bodies[self.links[i]].rotation().angle());
            self.unwrapped_link_rad[i].update(link);
            let rotor =
                self.rotors[i].map_or(link, |r| f64::from(self.world.bodies[r].rotation().angle()));
            self.unwrapped_rotor_rad[i].update(rotor);
            self.link_rate_rad_s[i] =
                (self.unwrapped_link_rad[i].value_rad - link_before) / self.dt_s;
            self.rotor_rate_rad_s[i] =
                (self.unwrapped_rotor_rad[i].value_rad - rotor_before) / self.dt_s;
        }
    }

    fn world_point(&self, at: TablePoint) -> Vec2 {
        let contact = self.contacts[at as usize];
        self.world.bodies[contact.body]
            .position()
            .transform_point(contact.local)
    }

    /// Angle of the proximal link of `axis` (theta1 or theta2), unwrapped, rad.
    pub(crate) fn proximal_angle_rad(&self, axis: Axis) -> f64 {
        self.unwrapped_link_rad[axis.index()].value_rad
    }

    /// Angular velocity of the proximal link of `axis` over the last step, rad/s.
    pub(crate) fn proximal_rate_rad_s(&self, axis: Axis) -> f64 {
        self.link_rate_rad_s[axis.index()]
    }

    /// Output-side angle of the rotor of `axis`, unwrapped, rad: the link's angle when the
    /// drive is rigid.
    pub(crate) fn rotor_angle_rad(&self, axis: Axis) -> f64 {
        self.unwrapped_rotor_rad[axis.index()].value_rad
    }

    /// Output-side angular velocity of the rotor of `axis` over the last step, rad/s.
    pub(crate) fn rotor_rate_rad_s(&self, axis: Axis) -> f64 {
        self.rotor_rate_rad_s[axis.index()]
    }

    /// Position of E or F, mm.
    pub(crate) fn position_mm(&self, at: TablePoint) -> Point {
        let contact = self.contacts[at as usize];
        let body = &self.world.bodies[contact.body];
        from_m(body.position().transform_point(contact.local))
    }

    /// Velocity of E or F over the last step, mm/s.
    pub(crate) fn velocity_mm_s(&self, at: TablePoint) -> Point {
        from_m(self.point_velocity_m_s[at as usize])
    }

    /// The largest gap between the two bodies' copies of any pivot.
    pub(crate) fn closure_gap(&self) -> ClosureGap {
        let mut worst = ClosureGap {
            pivot: "",
            gap_mm: 0.0,
        };
        for p in &self.pivots {
            let w1 = self.world.bodies[p.body1]
                .position()
                .transform_point(p.local1);
            let w2 = self.world.bodies[p.body2]
                .position()
                .transform_point(p.local2);
            let gap_mm = f64::from((w1 - w2).length()) * 1e3;
            if gap_mm >= worst.gap_mm {
                worst = ClosureGap {
                    pivot: p.name,
                    gap_mm,
                };
            }
        }
        worst
    }

    /// Kinetic state of every body, for determinism checks: position x, y, angle, linear and
    /// angular velocity, as raw bits.
    pub(crate) fn state_bits(&self) -> Vec<u32> {
        let mut out = Vec::new();
        for h in self.links.iter().chain(self.rotors.iter().flatten()) {
            let b = &self.world.bodies[*h];
            let t = b.translation();
            let v = b.linvel();
            for x in [t.x, t.y, b.rotation().angle(), v.x, v.y, b.angvel()] {
                out.push(x.to_bits());
            }
        }
        out
    }
}

/// Translational mass given to a rotor body: it is pinned at O, so only its rotation
/// matters; a small non-zero mass keeps rapier's mass matrix regular.
const ROTOR_MASS_KG: f32 = 0.05;

/// An angle followed across the +-pi wrap of rapier's rotation, in `f64`.
#[derive(Debug, Clone, Copy)]
struct Unwrapped {
    last_wrapped_rad: f64,
    value_rad: f64,
}

impl Unwrapped {
    /// Starts at `wrapped_rad` plus the whole turns that bring it nearest `near_rad`.
    fn new(wrapped_rad: f64, near_rad: f64) -> Self {
        let turns = ((near_rad - wrapped_rad) / (2.0 * PI)).round();
        Self {
            last_wrapped_rad: wrapped_rad,
            value_rad: wrapped_rad + turns * 2.0 * PI,
        }
    }

    fn update(&mut self, wrapped_rad: f64) {
        let mut delta = wrapped_rad - self.last_wrapped_rad;
        if delta > PI {
            delta -= 2.0 * PI;
        } else if delta < -PI {
            delta += 2.0 * PI;
        }
        self.value_rad += delta;
        self.last_wrapped_rad = wrapped_rad;
    }
}

fn to_m(p: Point) -> Vec2 {
    Vec2::new((p.x_mm * 1e-3) as f32, (p.y_mm * 1e-3) as f32)
}

fn from_m(v: Vec2) -> Point {
    Point::new(f64::from(v.x) * 1e3, f64::from(v.y) * 1e3)
}
