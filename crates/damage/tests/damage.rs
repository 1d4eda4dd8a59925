//! Damage rectangles: what a frame has to draw again, and the shapes or primitives that draw
//! it; the one tracker of the desktop window's compositor and the page's web painter.

use egui::epaint::{ClippedPrimitive, ClippedShape, Primitive};
use egui::{Color32, Mesh, Pos2, Rect, Shape, TextureId, pos2, vec2};
use peri_damage::{Damage, DamageTracker, redraw_primitives, redraw_shapes};

const SCREEN: Rect = Rect {
    min: Pos2::ZERO,
    max: pos2(1280.0, 800.0),
};

fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> Rect {
    Rect::from_min_max(pos2(x0, y0), pos2(x1, y1))
}

fn filled(r: Rect, c: Color32) -> ClippedShape {
    ClippedShape::new(SCREEN, Shape::rect_filled(r, 0.0, c))
}

/// Three boxes, the middle one at `x`.
fn frame(x: f32) -> Vec<ClippedShape> {
    vec![
        filled(rect(10.0, 10.0, 50.0, 50.0), Color32::RED),
        filled(rect(x, 100.0, x + 20.0, 120.0), Color32::GREEN),
        filled(rect(900.0, 600.0, 950.0, 650.0), Color32::BLUE),
    ]
}

fn rects(d: Damage) -> Vec<Rect> {
    match d {
        Damage::Rects(r) => r,
        Damage::Full => panic!("everything damaged"),
    }
}

#[test]
fn the_first_frame_is_drawn_whole_and_an_unchanged_one_not_at_all() {
    let mut t = DamageTracker::default();
    t.frame(&frame(200.0), 1.0, SCREEN, &[], false);
    assert_eq!(t.take(), Damage::Full);
    t.frame(&frame(200.0), 1.0, SCREEN, &[], false);
    assert_eq!(rects(t.take()), []);
}

#[test]
fn a_moved_shape_damages_where_it_was_and_where_it_is_with_a_margin_in_whole_pixels() {
    let mut t = DamageTracker::default();
    t.frame(&frame(200.0), 1.5, SCREEN, &[], false);
    t.take();
    t.frame(&frame(203.3), 1.5, SCREEN, &[], false);
    let r = rects(t.take());
    assert_eq!(r.len(), 1, "{r:?}");
    let r = r[0];
    // Old 200..220 and new 203.3..223.3 (× 100..120), 3 points wider, snapped out to pixels.
    assert!(r.contains_rect(rect(197.0, 97.0, 226.3, 123.0)), "{r:?}");
    assert!(r.width() < 31.0 && r.height() < 28.0, "{r:?}");
    for v in [r.min.x, r.min.y, r.max.x, r.max.y] {
        let px = v * 1.5;
        assert!(
            (px - px.round()).abs() < 1e-3,
            "{r:?} is not on the pixel grid"
        );
    }
    // Untouched: the red and blue boxes.
    assert!(!r.intersects(rect(10.0, 10.0, 50.0, 50.0)));
    assert!(!r.intersects(rect(900.0, 600.0, 950.0, 650.0)));
}

#[test]
fn a_shape_that_disappears_or_appears_is_damage_and_clipping_bounds_it() {
    let mut t = DamageTracker::default();
    t.frame(&frame(200.0), 1.0, SCREEN, &[], false);
    t.take();
    let mut fewer = frame(200.0);
    fewer.pop();
    t.frame(&fewer, 1.0, SCREEN, &[], false);
    let r = rects(t.take());
    assert_eq!(r, [rect(897.0, 597.0, 953.0, 653.0)]);
    // A new shape mostly outside its clip rectangle damages only the clipped part.
    let mut more = fewer.clone();
    more.push(ClippedShape::new(
        rect(0.0, 0.0, 100.0, 100.0),
        Shape::rect_filled(rect(90.0, 90.0, 400.0, 400.0), 0.0, Color32::WHITE),
    ));
    t.frame(&more, 1.0, SCREEN, &[], false);
    assert_eq!(rects(t.take()), [rect(87.0, 87.0, 101.0, 101.0)]);
    // A popup growing into place: its shapes, and its clip rectangle, are moved after
    // tessellation (here clipped on its left and top edges, where the screen was).
    let mut popup = ClippedShape::new(
        SCREEN,
        Shape::rect_filled(rect(0.0, 0.0, 10.0, 10.0), 0.0, Color32::WHITE),
    );
    popup.transform(egui::emath::TSTransform::new(vec2(600.0, 300.0), 2.0));
    more.push(popup);
    t.frame(&more, 1.0, SCREEN, &[], false);
    assert_eq!(rects(t.take()), [rect(599.0, 299.0, 623.0, 323.0)]);
}

#[test]
fn an_image_of_a_user_texture_is_drawn_again_every_frame_where_they_change() {
    let image = |id| {
        ClippedShape::new(
            SCREEN,
            Shape::Vec(vec![
                Shape::rect_filled(rect(300.0, 0.0, 960.0, 46.0), 0.0, Color32::from_gray(16)),
                Shape::image(
                    id,
                    rect(300.0, 46.0, 960.0, 275.0),
                    rect(0.0, 0.0, 1.0, 1.0),
                    Color32::WHITE,
                ),
            ]),
        )
    };
    let mut t = DamageTracker::user_textures_change();
    t.frame(&[image(TextureId::User(7))], 1.0, SCREEN, &[], false);
    t.take();
    t.frame(&[image(TextureId::User(7))], 1.0, SCREEN, &[], false);
    // The image, not the strip above it (egui's own colours do not change behind its back).
    assert_eq!(rects(t.take()), [rect(297.0, 43.0, 963.0, 278.0)]);
    // egui's own texture (the font atlas) only when the shape changes.
    t.frame(&[image(TextureId::Managed(0))], 1.0, SCREEN, &[], false);
    t.take();
    t.frame(&[image(TextureId::Managed(0))], 1.0, SCREEN, &[], false);
    assert_eq!(rects(t.take()), []);
    // A tracker whose user textures change only when it says so: named, damage though equal.
    let mut t = DamageTracker::default();
    t.frame(&[image(TextureId::User(7))], 1.0, SCREEN, &[], false);
    t.take();
    t.frame(&[image(TextureId::User(7))], 1.0, SCREEN, &[], false);
    assert_eq!(rects(t.take()), []);
    t.frame(
        &[image(TextureId::User(7))],
        1.0,
        SCREEN,
        &[TextureId::User(7)],
        false,
    );
    assert_eq!(rects(t.take()), [rect(297.0, 43.0, 963.0, 278.0)]);
}

#[test]
fn new_textures_a_new_scale_or_size_or_a_paint_callback_damage_everything() {
    let mut t = DamageTracker::default();
    t.frame(&frame(200.0), 1.0, SCREEN, &[], false);
    t.take();
    t.frame(&frame(200.0), 1.0, SCREEN, &[], true);
    assert_eq!(t.take(), Damage::Full);
    t.frame(&frame(200.0), 2.0, SCREEN, &[], false);
    assert_eq!(t.take(), Damage::Full);
    t.frame(
        &frame(200.0),
        2.0,
        rect(0.0, 0.0, 1281.0, 800.0),
        &[],
        false,
    );
    assert_eq!(t.take(), Damage::Full);
    t.frame(
        &frame(200.0),
        2.0,
        rect(0.0, 0.0, 1281.0, 800.0),
        &[],
        false,
    );
    assert_eq!(rects(t.take()), []);
    // A paint callback draws what it likes: the frame is drawn whole (every frame).
    let mut with_callback = frame(200.0);
    with_callback.push(ClippedShape::new(
        SCREEN,
        egui::PaintCallback {
            rect: rect(0.0, 0.0, 10.0, 10.0),
            callback: std::sync::Arc::new(()),
        },
    ));
    for _ in 0..2 {
        t.frame(
            &with_callback,
            2.0,
            rect(0.0, 0.0, 1281.0, 800.0),
            &[],
            false,
        );
        assert_eq!(t.take(), Damage::Full);
    }
    // Damage is kept until it is taken: two frames' changes, then the painter takes both.
    t.frame(&frame(200.0), 1.0, SCREEN, &[], false);
    t.take();
    t.frame(&frame(300.0), 1.0, SCREEN, &[], false);
    t.frame(&frame(500.0), 1.0, SCREEN, &[], false);
    let r = rects(t.take());
    for x in [200.0, 300.0, 500.0] {
        let b = rect(x, 100.0, x + 20.0, 120.0);
        assert!(r.iter().any(|d| d.contains_rect(b)), "{b:?} not in {r:?}");
    }
    assert!(r.iter().all(|d| d.max.x < 530.0), "{r:?}");
}

#[test]
fn many_changes_are_merged_into_a_few_rectangles_that_cover_them_all() {
    let grid = |c: Color32| -> Vec<ClippedShape> {
        (0..40)
            .map(|k| {
                let (x, y) = ((k % 8) as f32 * 150.0, (k / 8) as f32 * 150.0);
                filled(rect(x + 5.0, y + 5.0, x + 25.0, y + 25.0), c)
            })
            .collect()
    };
    let mut t = DamageTracker::default();
    t.frame(&grid(Color32::RED), 1.0, SCREEN, &[], false);
    t.take();
    t.frame(&grid(Color32::GREEN), 1.0, SCREEN, &[], false);
    let r = rects(t.take());
    assert!(r.len() <= 6, "{} rectangles", r.len());
    for k in 0..40 {
        let (x, y) = ((k % 8) as f32 * 150.0, (k / 8) as f32 * 150.0);
        let b = rect(x + 5.0, y + 5.0, x + 25.0, y + 25.0);
        assert!(
            r.iter().any(|d| d.contains_rect(b)),
            "box {k} {b:?} not in {r:?}"
        );
    }
    for (i, a) in r.iter().enumerate() {
        for b in &r[i + 1..] {
            assert!(!a.intersects(*b), "{a:?} and {b:?} overlap");
        }
    }
}

#[test]
fn a_damaged_rectangle_is_cleared_then_drawn_with_only_the_triangles_that_touch_it() {
    // Two squares in one mesh: one inside the damage, one far away.
    let mut mesh = Mesh::with_texture(TextureId::Managed(0));
    mesh.add_colored_rect(rect(10.0, 10.0, 20.0, 20.0), Color32::RED);
    mesh.add_colored_rect(rect(500.0, 500.0, 510.0, 510.0), Color32::BLUE);
    let primitives = [
        ClippedPrimitive {
            clip_rect: SCREEN,
            primitive: Primitive::Mesh(mesh),
        },
        ClippedPrimitive {
            clip_rect: rect(600.0, 0.0, 700.0, 100.0),
            primitive: Primitive::Mesh(Mesh::default()),
        },
    ];
    let d = rect(0.0, 0.0, 40.0, 40.0);
    let clear = Color32::from_gray(248);
    let out = redraw_primitives(&primitives, &[d], clear);
    assert_eq!(out.len(), 2, "the clear and one clipped mesh");
    let Primitive::Mesh(fill) = &out[0].primitive else {
        panic!("the clear is a mesh")
    };
    assert_eq!(out[0].clip_rect, d);
    assert!(fill.vertices.iter().all(|v| v.color == clear));
    assert_eq!(fill.calc_bounds(), d);
    let Primitive::Mesh(m) = &out[1].primitive else {
        panic!("a mesh")
    };
    assert_eq!(out[1].clip_rect, d);
    assert_eq!((m.indices.len(), m.vertices.len()), (6, 4));
    assert_eq!(m.calc_bounds(), rect(10.0, 10.0, 20.0, 20.0));
    assert!(m.vertices.iter().all(|v| v.color == Color32::RED));
    assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
    // Two rectangles: each cleared and drawn on its own.
    let out = redraw_primitives(&primitives, &[d, d.translate(vec2(495.0, 495.0))], clear);
    assert_eq!(out.len(), 4);
}

#[test]
fn an_inserted_shape_damages_from_the_first_difference_to_the_last_only() {
    let mut a = frame(200.0);
    let mut t = DamageTracker::default();
    t.frame(&a, 1.0, SCREEN, &[], false);
    t.take();
    a.insert(1, filled(rect(400.0, 300.0, 420.0, 320.0), Color32::WHITE));
    t.frame(&a, 1.0, SCREEN, &[], false);
    let r = rects(t.take());
    assert_eq!(
        r,
        [rect(397.0, 297.0, 423.0, 323.0)],
        "the common beginning and end are not"
    );
    a.remove(1);
    t.frame(&a, 1.0, SCREEN, &[], false);
    assert_eq!(rects(t.take()), [rect(397.0, 297.0, 423.0, 323.0)]);
}

#[test]
fn redrawn_shapes_are_those_reaching_in_clipped_to_the_rectangle() {
    let shapes = frame(200.0);
    let r = rect(195.0, 95.0, 215.0, 115.0);
    let out = redraw_shapes(&shapes, &[r]);
    assert_eq!(out.len(), 1, "the one shape that reaches in");
    assert_eq!(out[0].shape, shapes[1].shape);
    assert!(out.iter().all(|c| r.contains_rect(c.clip_rect)));
    assert_eq!(
        peri_damage::pixel_rect(rect(1.2, 1.4, 3.3, 3.3), 2.0),
        [2, 3, 5, 4]
    );
}
