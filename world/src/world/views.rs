//! What the world's cameras see: the objects in a rover's view, and the
//! stereo pair and goal image rendered for the rovers that asked.

use protocol::messages::Pose;
use protocol::wire::{GoalSighting, Images, SensorFrame};

use super::World;
use crate::body::Body;
use crate::instruments::Instruments;
use crate::sensors::{ObjectKind, SceneObject};
use crate::view::Cameras;
use crate::vitals::Vitals;
use crate::zone::CacheState;

/// Which of a participant's images were rendered for the current tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Rendered {
    None,
    Stereo,
    WithGoal,
}

impl World {
    /// Renders the cameras of every rover that asked for images this tick;
    /// they arrive in its next tick.
    pub(super) fn render_requested(&mut self) {
        for i in 0..self.participants.len() {
            self.rendered[i] = Rendered::None;
            let Some(body) = self.bodies[i].as_ref() else { continue };
            if !self.staged[i].want_images || !body.alive() {
                continue;
            }
            let (x, y, heading) = (body.x_m, body.y_m, body.heading_rad);
            let mut objects = std::mem::take(&mut self.scene_objects);
            self.objects_in_view(Some(i), &mut objects);
            self.scene_objects = objects;
            let rover_cfg = &self.config.rover;
            let cams = self.cameras[i].get_or_insert_with(|| Box::new(Cameras::new(rover_cfg)));
            let goal = self.staged[i].want_goal_image;
            cams.render_if_changed(&self.terrain, x, y, heading, &self.scene_objects, goal);
            self.rendered[i] = if goal { Rendered::WithGoal } else { Rendered::Stereo };
        }
    }

    /// The images participant i gets this tick: its cameras' pair (and the
    /// goal image when it asked for that too), or the bench's payload.
    pub(super) fn images_for(&self, i: usize) -> Option<Images<'_>> {
        match self.cameras.get(i).and_then(|c| c.as_deref()) {
            Some(cams) if self.rendered[i] != Rendered::None => {
                let goal = self.rendered[i] == Rendered::WithGoal;
                Some(Images {
                    width: cams.stereo_model.width as u16,
                    height: cams.stereo_model.height as u16,
                    stereo: &cams.stereo_image,
                    goal_width: if goal { cams.goal_model.width as u16 } else { 0 },
                    goal_height: if goal { cams.goal_model.height as u16 } else { 0 },
                    goal: if goal { &cams.goal_image } else { &[] },
                })
            }
            _ => (!self.bench_payload.is_empty()).then(|| Images {
                width: 256,
                height: (self.bench_payload.len() / 512) as u16,
                stereo: &self.bench_payload,
                goal_width: 0,
                goal_height: 0,
                goal: &[],
            }),
        }
    }

    /// The objects a camera sees besides the terrain's rocks: lying caches,
    /// beacons, the other rovers (not `viewer`) and the lander.
    pub fn objects_in_view(&self, viewer: Option<usize>, out: &mut Vec<SceneObject>) {
        let object =
            |x_m, y_m, radius_m, height_m, shade, kind| SceneObject { x_m, y_m, radius_m, height_m, shade, kind };
        out.clear();
        for c in self.zone.caches.iter().filter(|c| c.state == CacheState::Lying) {
            out.push(object(c.x_m, c.y_m, 0.15, 0.3, 235, ObjectKind::Cache));
        }
        for b in &self.beacons {
            out.push(object(b.x_m, b.y_m, 0.03, 0.8, 250, ObjectKind::Beacon));
        }
        for (k, other) in self.bodies.iter().enumerate() {
            if let Some(o) = other.as_ref().filter(|_| Some(k) != viewer) {
                out.push(object(o.x_m, o.y_m, 0.3, 0.35, 200, ObjectKind::Rover));
            }
        }
        out.push(object(self.zone.lander_x_m, self.zone.lander_y_m, 1.0, 1.0, 220, ObjectKind::Lander));
    }

    pub(super) fn sense(&self, body: &Body, vitals: Option<&Vitals>, inst: Option<&Instruments>) -> SensorFrame {
        let range = self.config.rover.goal_camera_range_m;
        let goal = self
            .zone
            .caches
            .iter()
            .enumerate()
            .filter(|(_, c)| c.state == CacheState::Lying)
            .map(|(i, c)| (i, body.distance_to(c.x_m, c.y_m), c))
            .filter(|(_, d, _)| *d <= range)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, d, c)| GoalSighting {
                cache: i as u8,
                range_m: d as f32,
                bearing_rad: body.bearing_to(c.x_m, c.y_m) as f32,
            });
        SensorFrame {
            pose: Pose { x_m: body.x_m as f32, y_m: body.y_m as f32, heading_rad: body.heading_rad as f32 },
            lander: self.brief.lander,
            speed_mps: body.speed_mps as f32,
            battery: vitals.map_or(0.0, |v| v.state_of_charge() as f32),
            internal_temp_c: vitals.map_or(0.0, |v| v.internal_temp_c() as f32),
            carrying: body.carrying,
            goal,
            blocked: body.blocked_ticks > 0,
            odometry: inst.map_or_else(Pose::default, Instruments::odometry_pose),
            accel_mps2: inst.map_or([0.0; 3], |m| m.imu_now.accel_mps2.map(|a| a as f32)),
            yaw_rate_radps: inst.map_or(0.0, |m| m.imu_now.yaw_rate_radps as f32),
            sun_heading_rad: inst.and_then(|m| m.sun_heading_rad.map(|h| h as f32)),
            beacons: inst.map_or([None; 4], Instruments::beacon_fixes),
            daylight: self.daylight,
        }
    }
}
