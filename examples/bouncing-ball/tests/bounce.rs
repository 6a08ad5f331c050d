//! BouncingBall through the layer's safe `Instance` API, as a master drives it: the first
//! touch-down and the height of the first rebound follow from the closed form, the number of
//! bounces does not depend on the communication step, and the layer refuses what the table
//! forbids.

use bouncing_ball::generated::{vr, GUID};
use bouncing_ball::BouncingBall;
use fmi_layer::{Instance, Status};

fn ready(height0: f64, restitution: f64) -> Instance<BouncingBall> {
    let mut ball = Instance::<BouncingBall>::instantiate(Some("ball"), 1, Some(GUID), None, false)
        .expect("instantiate");
    assert_eq!(
        ball.setup_experiment(false, 0.0, 0.0, false, 0.0),
        Status::Ok
    );
    assert_eq!(ball.enter_initialization_mode(), Status::Ok);
    assert_eq!(
        ball.set_real(
            Some(&[vr::BALL_HEIGHT0, vr::BALL_RESTITUTION]),
            Some(&[height0, restitution])
        ),
        Status::Ok
    );
    assert_eq!(ball.exit_initialization_mode(), Status::Ok);
    ball
}

fn read(ball: &mut Instance<BouncingBall>, r: u32) -> f64 {
    let mut x = [f64::NAN];
    assert_eq!(ball.get_real(Some(&[r]), Some(&mut x)), Status::Ok);
    x[0]
}

#[test]
fn the_first_bounce_and_rebound_follow_the_closed_form() {
    let (h0, e, g) = (2.0, 0.5, 9.81);
    let mut ball = ready(h0, e);
    let t_hit = (2.0 * h0 / g).sqrt();
    assert_eq!(ball.do_step(0.0, t_hit * 0.999, true), Status::Ok);
    assert_eq!(read(&mut ball, vr::BOUNCES), 0.0);
    // at the apex of the first rebound the ball is at e^2 h0
    let v_up = e * g * t_hit;
    let t_apex = t_hit + v_up / g;
    assert_eq!(
        ball.do_step(t_hit * 0.999, t_apex - t_hit * 0.999, true),
        Status::Ok
    );
    assert_eq!(read(&mut ball, vr::BOUNCES), 1.0);
    let apex = read(&mut ball, vr::BALL_HEIGHT);
    assert!(
        (apex - e * e * h0).abs() < 1e-12,
        "apex {apex}, expected {}",
        e * e * h0
    );
    assert!(read(&mut ball, vr::BALL_VELOCITY).abs() < 1e-12);
}

#[test]
fn the_bounces_do_not_depend_on_the_communication_step() {
    let run = |h: f64| {
        let mut ball = ready(1.0, 0.7);
        let mut t = 0.0;
        while t < 3.0 - 1e-9 {
            assert_eq!(ball.do_step(t, h, true), Status::Ok);
            t += h;
        }
        (
            read(&mut ball, vr::BOUNCES),
            read(&mut ball, vr::BALL_HEIGHT),
        )
    };
    let (one, many) = (run(3.0), run(0.01));
    assert_eq!(one.0, many.0);
    assert!(one.0 > 5.0, "{one:?}");
    assert!((one.1 - many.1).abs() < 1e-9, "{one:?} vs {many:?}");
}

#[test]
fn the_layer_refuses_what_the_table_forbids() {
    let mut ball = Instance::<BouncingBall>::instantiate(Some("ball"), 1, Some(GUID), None, false)
        .expect("instantiate");
    // out of range, and an output
    assert_eq!(
        ball.set_real(Some(&[vr::BALL_RESTITUTION]), Some(&[1.5])),
        Status::Error
    );
    assert_eq!(
        ball.set_real(Some(&[vr::BALL_HEIGHT]), Some(&[1.0])),
        Status::Error
    );
    // Model Exchange is not declared, a wrong GUID is refused
    assert!(Instance::<BouncingBall>::instantiate(Some("b"), 0, Some(GUID), None, false).is_none());
    assert!(
        Instance::<BouncingBall>::instantiate(Some("b"), 1, Some("{x}"), None, false).is_none()
    );
    // a step before initialization is a state error
    assert_eq!(ball.do_step(0.0, 0.1, true), Status::Error);
}
