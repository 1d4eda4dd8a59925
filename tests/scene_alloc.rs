//! A steady frame allocates nothing: rebuilding a scene of the same shape into the same
//! `SceneData` reuses its buffers. Counted with a global allocator, per thread, so the test
//! harness's own allocations on other threads do not count.

use peri::model::params::Params;
use peri::model::robot::{Gait, Robot};
use peri::scene::compose::{gait_scene, pose_scene};
use peri::scene::{SceneData, SceneOptions, SceneState, build, build_with};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread by `f`.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn the_counter_sees_allocations() {
    let n = allocations(|| {
        std::hint::black_box(vec![1u8; 16]);
    });
    assert_eq!(n, 1);
}

#[test]
fn steady_frames_do_not_allocate() {
    let robot = Robot::new(&Params::defaults());
    let mut p5 = Params::defaults();
    p5.cell.sides = 5;
    p5.cell.folded_twist_deg = 70.0;
    let five = Robot::new(&p5);
    let rest = gait_scene(&robot, Gait::Forward, 0, false).unwrap();
    let step4 = gait_scene(&robot, Gait::Left, 4, false).unwrap();
    let sliding = {
        let s = gait_scene(&robot, Gait::Forward, 1, false).unwrap();
        SceneState {
            robot: s.robot.clone().with_sliding(true, true),
            ..s
        }
    };
    let contracting = {
        let s = gait_scene(&robot, Gait::Right, 3, false).unwrap();
        SceneState {
            robot: s
                .robot
                .clone()
                .placed(s.robot.back, false)
                .with_sliding(false, true),
            ..s
        }
    };
    let ghost = gait_scene(&robot, Gait::Forward, 4, true).unwrap();
    let posed = pose_scene(&robot, 0.8, 1.4, true).unwrap();
    let pentagon = gait_scene(&five, Gait::Forward, 2, true).unwrap();
    for (name, state) in [
        ("rest", &rest),
        ("left step 4", &step4),
        ("sliding", &sliding),
        ("contracting, sliding", &contracting),
        ("ghost", &ghost),
        ("pose with ghost and trace", &posed),
        ("five sides", &pentagon),
    ] {
        let mut data = SceneData::default();
        build(state, &mut data);
        let first = data.clone();
        let n = allocations(|| build(state, &mut data));
        assert_eq!(n, 0, "{name}: {n} allocations in a steady frame");
        assert_eq!(data, first, "{name}: same frame");
        // Several frames in a row, too.
        let n = allocations(|| {
            for _ in 0..3 {
                build(state, &mut data);
            }
        });
        assert_eq!(n, 0, "{name}: {n} allocations over three frames");
    }
    // With other options, too: the link chain on, bellows or creases off.
    let links = SceneOptions {
        links: true,
        ..SceneOptions::default()
    };
    let bare = SceneOptions {
        creases: false,
        bellows: false,
        links: false,
    };
    let everything_off_but_links = SceneOptions {
        creases: false,
        bellows: false,
        links: true,
    };
    for (name, state, options) in [
        ("links, left step 4", &step4, links),
        ("links, pose with ghost and trace", &posed, links),
        ("links, contracting", &contracting, links),
        ("links, five sides", &pentagon, links),
        ("no bellows or creases", &ghost, bare),
        ("links only", &sliding, everything_off_but_links),
    ] {
        let mut data = SceneData::default();
        build_with(state, &options, &mut data);
        let first = data.clone();
        let n = allocations(|| {
            for _ in 0..3 {
                build_with(state, &options, &mut data);
            }
        });
        assert_eq!(n, 0, "{name}: {n} allocations over three frames");
        assert_eq!(data, first, "{name}: same frame");
        if options.links {
            assert!(!data.overlay.is_empty() && !data.overlay_lines.is_empty());
        }
    }
    // Sanity: the scenes do draw something, and chevrons are among the lines when sliding.
    let mut data = SceneData::default();
    build(&sliding, &mut data);
    assert!(data.lines.iter().any(|v| v.color == peri::colors::SLIDING));
    assert!(!data.opaque.is_empty() && !data.translucent.is_empty());
    // The scale bar's label is among what a steady frame rewrites without allocating.
    let n = allocations(|| build(&sliding, &mut data));
    assert_eq!(n, 0);
    assert_eq!(
        data.scale_label.as_ref().map(|(_, text)| text.as_str()),
        Some("50 mm")
    );
}
