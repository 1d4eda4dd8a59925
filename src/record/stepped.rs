//! A GIF recording made a little at a time by its caller, in memory: for a browser page,
//! which has one thread, no files and cannot wait for its GPU. [`SteppedGif::step`] does what
//! fits in a time budget and returns; the frames are the ones `record` makes for the same
//! [`RecordSpec`] (the same crawl, cameras, caption and scale label), read back from the GPU
//! over later steps ([`Headless::start_read`]).
//!
//! Colours: `record` quantises every frame on its own (NeuQuant, in parallel); here the first
//! frame's palette (NeuQuant on a sixteenth of its pixels) serves every frame through a
//! 32 × 32 × 32 lookup table, so a frame costs a table lookup per pixel and its LZW coding.
//! The scene's colours do not change from frame to frame, so one palette fits them all.

use super::animation::{Cameras, RecordError, RecordPlan, RecordSpec, RecordSummary};
use super::encode::OutputKind;
use super::overlay;
use crate::model::robot::{Robot, TraceSample};
use crate::render::headless::PendingRead;
use crate::render::{Headless, RenderError};
use crate::scene::anim::{Crawl, Scratch};
use crate::scene::camera::{Camera, CameraPreset, Follow};
use crate::scene::mesh::Bounds;
use crate::scene::{SceneData, SceneState, build};
use std::time::Duration;
use web_time::Instant;

/// What the recording is doing.
enum Stage {
    /// Planning the cameras: the next frame to look at.
    Follow(usize, Box<crate::scene::camera::FollowBuilder>),
    Bounds(usize, Bounds),
    /// Frame `next` is drawn and on its way back (`pending`), or about to be drawn.
    Frames {
        cameras: Box<Cameras>,
        next: usize,
        pending: Option<PendingRead>,
    },
}

/// The 256 colours of the recording and, for each colour of 5 bits per channel, the index
/// of the nearest.
struct Palette {
    rgb: Vec<u8>,
    lut: Vec<u8>,
}

impl Palette {
    fn of(rgba: &[u8]) -> Palette {
        // A sixteenth of the pixels (every fourth of every fourth row is as good a sample
        // of a rendered scene as all of them, at a sixteenth of the cost).
        let sample: Vec<u8> = rgba
            .chunks_exact(4)
            .step_by(4)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let nq = color_quant::NeuQuant::new(10, 256, &sample);
        let rgb = nq.color_map_rgb();
        let lut = (0..32 * 32 * 32)
            .map(|k: usize| {
                let c = |shift: usize| (((k >> shift) & 31) << 3 | 4) as u8;
                nq.index_of(&[c(10), c(5), c(0), 255]) as u8
            })
            .collect();
        Palette { rgb, lut }
    }

    fn index(&self, rgba: &[u8], out: &mut Vec<u8>) {
        out.clear();
        out.extend(rgba.chunks_exact(4).map(|p| {
            let k =
                ((p[0] as usize >> 3) << 10) | ((p[1] as usize >> 3) << 5) | (p[2] as usize >> 3);
            self.lut[k]
        }));
    }
}

/// A leg of the crawl with its samples owned.
struct OwnedLeg {
    rows: Vec<TraceSample>,
    steps: usize,
    label: Option<std::sync::Arc<str>>,
    exact: Option<crate::scene::anim::Exact>,
}

/// The crawl of `legs` in `order`.
fn crawl_of<'a>(robot: &'a Robot, legs: &'a [OwnedLeg], order: &[usize]) -> Crawl<'a> {
    let legs = legs
        .iter()
        .map(|l| crate::scene::anim::Leg {
            rows: l.rows.as_slice().into(),
            steps: l.steps,
            label: l.label.clone(),
            exact: l.exact,
        })
        .collect();
    Crawl::route(robot, legs, order)
}

/// A GIF of `spec` made step by step (see the module's notes).
pub struct SteppedGif {
    spec: RecordSpec,
    plan: RecordPlan,
    robot: Box<Robot>,
    /// The kinds of cycle traced (one for a gait), which one each cycle crawls, and the
    /// crawl's frames recorded, in order (see `animation::crawl_of`).
    legs: Vec<OwnedLeg>,
    order: Vec<usize>,
    picked: Vec<usize>,
    stage: Stage,
    target: Headless,
    scratch: Scratch,
    state: Option<SceneState>,
    data: SceneData,
    rgba: Vec<u8>,
    indices: Vec<u8>,
    palette: Option<Palette>,
    gif: gif::Encoder<Vec<u8>>,
    done: usize,
}

impl SteppedGif {
    /// Checks `spec` as for a download (`RecordSpec::check_download`: a GIF), samples the
    /// crawl and has `target` make the frames' target of `width` × `height` pixels (e.g.
    /// `Headless::sibling` of a view's, which compiles no shader again).
    pub fn new(
        spec: RecordSpec,
        target: impl FnOnce(u32, u32) -> Result<Headless, RenderError>,
    ) -> Result<SteppedGif, RecordError> {
        let plan = spec.check_download()?;
        debug_assert_eq!(plan.kind, OutputKind::Gif);
        let robot = Box::new(Robot::new(&spec.params));
        let (legs, order) = match &spec.route {
            Some(route) => {
                let (prims, order) = route.primitives(&robot)?;
                let legs = crate::scene::anim::primitive_legs(&robot, &prims, plan.dt_s / 4.0)?
                    .into_iter()
                    .map(|l| OwnedLeg {
                        rows: l.rows.into_owned(),
                        steps: l.steps,
                        label: l.label,
                        exact: l.exact,
                    })
                    .collect();
                (legs, order)
            }
            None => (
                vec![OwnedLeg {
                    rows: robot.trace(&spec.gait.schedule_rad(), plan.dt_s)?,
                    steps: crate::model::robot::GAIT_STEPS,
                    label: None,
                    exact: None,
                }],
                vec![0; spec.cycles],
            ),
        };
        let picked = {
            let crawl = crawl_of(&robot, &legs, &order);
            match spec.route {
                Some(_) => crawl.clock(plan.dt_s),
                None => (0..crawl.len()).collect(),
            }
        };
        let (w, h) = (spec.width, spec.height);
        let target = target(w, h)?;
        let (gw, gh) = (w as u16, h as u16);
        let failed = |e: gif::EncodingError| RecordError::Failure(format!("GIF: {e}"));
        let mut gif = gif::Encoder::new(Vec::new(), gw, gh, &[]).map_err(failed)?;
        gif.set_repeat(gif::Repeat::Infinite).map_err(failed)?;
        let aspect = w as f32 / h as f32;
        let stage = match spec.camera.preset() {
            Some(_) => Stage::Bounds(0, Bounds::EMPTY),
            None => Stage::Follow(0, Box::new(Follow::builder(aspect))),
        };
        Ok(SteppedGif {
            spec,
            plan,
            robot,
            legs,
            order,
            picked,
            stage,
            target,
            scratch: Scratch::default(),
            state: None,
            data: SceneData::default(),
            rgba: vec![0; w as usize * h as usize * 4],
            indices: Vec::new(),
            palette: None,
            gif,
            done: 0,
        })
    }

    /// Frames encoded so far, and in all.
    pub fn progress(&self) -> (usize, usize) {
        (self.done, self.plan.frames)
    }

    /// Works for about `budget` (a frame's encoding is not cut short) or until it must wait
    /// for the GPU; returns the GIF's bytes and what they hold once the last frame is in.
    pub fn step(
        &mut self,
        budget: Duration,
    ) -> Result<Option<(Vec<u8>, RecordSummary)>, RecordError> {
        let end = Instant::now() + budget;
        let crawl = crawl_of(&self.robot, &self.legs, &self.order);
        let picked = &self.picked;
        let frames = picked.len().min(self.plan.frames);
        let aspect = self.spec.width as f32 / self.spec.height as f32;
        loop {
            match &mut self.stage {
                Stage::Follow(next, builder) => {
                    while *next < frames && Instant::now() < end {
                        crawl.add_to_follow(picked[*next], builder, &mut self.scratch);
                        *next += 1;
                    }
                    if *next < frames {
                        return Ok(None);
                    }
                    let builder = std::mem::replace(builder, Box::new(Follow::builder(aspect)));
                    self.stage = Stage::Frames {
                        cameras: Box::new(Cameras::Follow(builder.finish())),
                        next: 0,
                        pending: None,
                    };
                }
                Stage::Bounds(next, bounds) => {
                    while *next < frames && Instant::now() < end {
                        let robot = next.is_multiple_of(4) || *next + 1 == frames;
                        crawl.add_to_bounds(picked[*next], bounds, &mut self.scratch, robot);
                        *next += 1;
                    }
                    if *next < frames {
                        return Ok(None);
                    }
                    if let Some(r) = &self.spec.route {
                        crate::scene::floor_items(
                            &r.obstacles,
                            r.goal,
                            &mut SceneData::default(),
                            Some(bounds),
                        );
                    }
                    // (A preset camera: the follow camera plans in `Stage::Follow`.)
                    let preset = self.spec.camera.preset().unwrap_or(CameraPreset::Iso);
                    let camera = Camera::framing(preset, bounds, aspect);
                    self.stage = Stage::Frames {
                        cameras: Box::new(Cameras::Fixed(camera)),
                        next: 0,
                        pending: None,
                    };
                }
                Stage::Frames {
                    cameras,
                    next,
                    pending,
                } => {
                    if let Some(p) = pending {
                        let Some(read) = self.target.finish_read(p, &mut self.rgba) else {
                            return Ok(None);
                        };
                        read?;
                        *pending = None;
                        let i = *next - 1;
                        let caption = self.spec.overlay.then(|| crawl.frame(picked[i])).flatten();
                        let labels = Labels {
                            scene: &self.data,
                            camera: cameras.at(i),
                            caption: caption.map(|f| f.caption()),
                        };
                        encode(
                            &self.spec,
                            &mut self.rgba,
                            labels,
                            (&mut self.palette, &mut self.indices),
                            &mut self.gif,
                        )?;
                        self.done += 1;
                        if self.done == frames {
                            return self.finish().map(Some);
                        }
                    }
                    if Instant::now() >= end {
                        return Ok(None);
                    }
                    // The next frame: its scene, drawn and sent back.
                    let Some(f) = picked.get(*next).and_then(|&k| crawl.frame(k)) else {
                        return self.finish().map(Some);
                    };
                    let s = self.state.get_or_insert_with(|| SceneState {
                        robot: f.robot.clone(),
                        ghost: None,
                        trace_mm: Vec::with_capacity(frames),
                    });
                    s.robot = f.robot;
                    s.trace_mm.push(f.front_mm);
                    build(s, &mut self.data);
                    if let Some(r) = &self.spec.route {
                        crate::scene::floor_items(&r.obstacles, r.goal, &mut self.data, None);
                    }
                    *pending = Some(self.target.start_read(&self.data, &cameras.at(*next)));
                    *next += 1;
                }
            }
        }
    }

    fn finish(&mut self) -> Result<(Vec<u8>, RecordSummary), RecordError> {
        let gif = std::mem::replace(
            &mut self.gif,
            gif::Encoder::new(Vec::new(), 1, 1, &[])
                .map_err(|e| RecordError::Failure(format!("GIF: {e}")))?,
        );
        let bytes = gif
            .into_inner()
            .map_err(|e| RecordError::Failure(format!("cannot finish the GIF: {e}")))?;
        let (w, h) = (self.spec.width, self.spec.height);
        Ok((
            bytes,
            RecordSummary {
                out: self.spec.out.clone(),
                kind: OutputKind::Gif,
                frames: self.done,
                width: w,
                height: h,
                written_size: (w, h),
                fps: self.spec.fps,
                seconds: self.done as f64 / self.spec.fps as f64,
                adapter: self.target.ctx.describe(),
            },
        ))
    }
}

/// What is burnt into a frame: the scale bar's label (from its scene and camera) and the
/// caption, if asked for.
struct Labels<'a> {
    scene: &'a SceneData,
    camera: Camera,
    caption: Option<String>,
}

/// Burns `labels` into a frame's pixels and adds it to the GIF (with the recording's palette,
/// made from this frame if it is the first).
fn encode(
    spec: &RecordSpec,
    rgba: &mut [u8],
    labels: Labels,
    (palette, indices): (&mut Option<Palette>, &mut Vec<u8>),
    gif: &mut gif::Encoder<Vec<u8>>,
) -> Result<(), RecordError> {
    let (w, h) = (spec.width, spec.height);
    overlay::scale_label(rgba, w, h, labels.scene, &labels.camera);
    if let Some(text) = &labels.caption {
        overlay::caption(rgba, w, h, text);
    }
    let palette = palette.get_or_insert_with(|| Palette::of(rgba));
    palette.index(rgba, indices);
    let frame = gif::Frame {
        width: w as u16,
        height: h as u16,
        buffer: std::borrow::Cow::Borrowed(indices),
        palette: Some(palette.rgb.clone()),
        delay: (100 / spec.fps) as u16,
        ..gif::Frame::default()
    };
    gif.write_frame(&frame)
        .map_err(|e| RecordError::Failure(format!("encoding failed: {e}")))
}
