use grasplab::model::{Model, ContactSpec, GraspSpec};
use grasplab::trial::{execute_grasp, hold_test, TrialObserver, Phase};
use grasplab::world::World;
use nalgebra::{Point2, Vector2};
struct P(u64);
impl TrialObserver for P {
    fn on_step(&mut self, w: &World, ph: Phase) {
        self.0 += 1;
        if self.0 % 40 == 0 && true {
            let a = w.object_pose().angle_rad.to_degrees();
            let f: Vec<String> = (0..3).map(|i| { let c = w.tip_contact(i); let p = c.point_in_world.unwrap_or(Point2::origin()); format!("{:.2}N@({:.2},{:.2}) tip({:.2},{:.2})", c.normal_force_n, p.x*1e3, p.y*1e3, w.tip_in_world(i).x*1e3, w.tip_in_world(i).y*1e3)}).collect();
            let q: Vec<String> = (0..3).map(|i| { let q = w.joint_angles(i); format!("{:.3},{:.3},{:.3}", q[0], q[1], q[2])}).collect();
            if let Some(pair) = w.physics.narrow_phase.contact_pair(w.fingers[1].tip_collider, w.object_collider) {
                for m in pair.manifolds() { println!("   manifold n=({:.3},{:.3}) sub=({},{}) pts={:?} solver_contacts={}", m.data.normal.x, m.data.normal.y, m.subshape1, m.subshape2, m.points.iter().map(|p| (p.dist, p.data.impulse)).collect::<Vec<_>>(), m.data.solver_contacts.len()); }
                println!("   solver_manifolds {}", pair.solver_manifolds().len());
                let tq: Vec<String> = w.fingers[1].joints.iter().map(|jr| if let grasplab::world::JointRef::Impulse(h) = jr { let j = w.physics.impulse_joints.get(*h).unwrap(); let m = j.data.motors[2]; format!("tgt={:.4} imp/dt={:.3} lim={:?}", m.target_pos, m.impulse/0.002, j.data.limits[2].impulse/0.002) } else { String::new() }).collect();
                println!("   f2 motors {:?}", tq);
                let sl: Vec<String> = w.fingers[1].links.iter().map(|h| { let rb = &w.physics.bodies[*h]; format!("sleep={} enabled={} ang={:.4}", rb.is_sleeping(), rb.is_enabled(), rb.rotation().angle()) }).collect();
                println!("   f2 links {:?}", sl);
                let q = w.joint_angles(1);
                println!("   f2 measured q {:?} fk tip {:?} actual {:?}", q, w.chains[1].tip(&q), w.tip_in_world(1));
                let pts: Vec<String> = w.fingers[1].links.iter().map(|h| { let t = w.physics.bodies[*h].translation(); format!("({:.3},{:.3})", t.x*1e3, t.y*1e3) }).collect();
                println!("   f2 link origins {:?} fk {:?}", pts, w.chains[1].forward(&q).0.iter().take(4).map(|p| format!("({:.3},{:.3})", p.x*1e3, p.y*1e3)).collect::<Vec<_>>());
            } else { println!("   no pair"); }
            println!("{:?} t={:.2} ang={:.3}° com=({:.3},{:.3}) {:?} q3={:?}", ph, w.time_s, a, w.object_com_in_world().x*1e3, w.object_com_in_world().y*1e3, f, q);
        }
    }
}
fn main() {
    let mut m = Model::load(std::path::Path::new("scenes/default.toml")).unwrap();
    m.object.asset = grasplab::model::ObjectAsset::load(std::path::Path::new("assets/objects/l_shape.toml")).unwrap();
    let c = |x: f64, y: f64, nx: f64, ny: f64| ContactSpec { point: Point2::new(x*1e-3, y*1e-3), normal: Vector2::new(nx, ny) };
    let g = GraspSpec { contacts: vec![c(-12.5,25.0,0.0,-1.0), c(-25.0,0.0,1.0,0.0), c(0.0,-25.0,0.0,1.0)], forces_n: None };
    let mut p = P(0);
    let gr = execute_grasp(&m, &g, &mut p).ok().unwrap();
    println!("squeeze forces {:?} commanded {:?}", gr.report.contact_force_n, gr.report.squeeze_force_n);
    let r = hold_test(&m, gr, &mut p);
    println!("{:?} {}", r.cause, r.detail);
}
