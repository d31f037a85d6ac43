//! `c2hrl render`: one episode of a saved policy, drawn offscreen by MuJoCo's renderer and
//! encoded as an animated GIF. The episode is the cell's first evaluation episode (start state
//! from seed + 100, deterministic policy, spec §8), so the video shows what the recorded
//! return measured.

use std::path::{Path, PathBuf};

use algorithms::env::{Env, EnvError};
use algorithms::policy::{NonFiniteAction, PolicyScratch};
use algorithms::seeding::stream;

use crate::files::write_atomically;
use crate::run::saved_policy::{self, Loaded};
use crate::world::mujoco::{Camera, RenderError, Renderer};
use crate::world::tasks::TaskId;

/// What to render; `None` keeps the policy's own task and the cell's seed.
#[derive(Debug, Clone)]
pub struct RenderRequest {
    pub task: Option<String>,
    pub seed: Option<u64>,
    /// Simulated seconds at most (the episode may end sooner).
    pub seconds: f64,
    pub width: usize,
    pub height: usize,
    /// Frames per second of the video (every k-th simulation step is drawn).
    pub fps: f64,
}

impl Default for RenderRequest {
    fn default() -> Self {
        Self { task: None, seed: None, seconds: 10.0, width: 480, height: 360, fps: 25.0 }
    }
}

/// A rendered episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    pub path: PathBuf,
    pub task: TaskId,
    pub frames: usize,
    pub steps: usize,
    /// The return of the steps shown.
    pub episode_return: f64,
    /// Whether the episode ended (fell, or reached the time limit) within the video.
    pub episode_ended: bool,
}

/// The camera of `task`: tracking its root body from the side, at about the distance of
/// Gymnasium v4's `DEFAULT_CAMERA_CONFIG`.
#[must_use]
pub fn camera_for(task: TaskId) -> Camera {
    let distance = match task {
        TaskId::Hopper | TaskId::Swimmer => 3.0,
        TaskId::Walker2d | TaskId::Humanoid => 4.0,
        TaskId::HalfCheetah | TaskId::Ant => 5.0,
    };
    Camera { track_body: 1, distance, elevation: -20.0, azimuth: 90.0 }
}

/// Why a policy's episode could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    #[error(transparent)]
    Policy(#[from] saved_policy::SavedPolicyError),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Action(#[from] NonFiniteAction),
    #[error("encoding the GIF: {0}")]
    Gif(#[from] gif::EncodingError),
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
}

/// Renders the policy file `policy` into the GIF `out`.
pub fn render(policy: &Path, out: &Path, request: &RenderRequest) -> Result<Rendered, VideoError> {
    let Loaded { policy, header, task, mut env } = saved_policy::load(policy, request.task.as_deref())?;
    let model_path = env.model().path().to_owned();
    let mut renderer = Renderer::new(&model_path, request.width, request.height, camera_for(task))?;
    // The first evaluation episode's start state (algorithms::evaluation::Evaluator).
    let seed = request.seed.unwrap_or(header.seed) + algorithms::evaluation::EVAL_SEED_OFFSET;
    env.reset(&mut stream(seed, "eval/reset"))?;
    let every = ((1.0 / request.fps) / env.dt()).round().max(1.0) as usize;
    let delay = (every as f64 * env.dt() * 100.0).round().max(2.0) as u16;
    let max_steps = (request.seconds / env.dt()).ceil() as usize;
    let (width, height) = (request.width as u16, request.height as u16);
    let mut bytes = Vec::new();
    let mut encoder = gif::Encoder::new(&mut bytes, width, height, &[])?;
    encoder.set_repeat(gif::Repeat::Infinite)?;
    let (mut rgb, mut action, mut scratch) =
        (Vec::new(), vec![0.0; env.action_dim()], PolicyScratch::default());
    let (mut frames, mut steps, mut episode_return, mut ended) = (0, 0, 0.0, false);
    while steps < max_steps && !ended {
        if steps % every == 0 {
            renderer.draw(env.data_mut(), &mut rgb)?;
            // NeuQuant palette per frame; speed 10 is the crate's recommended balance.
            let mut frame = gif::Frame::from_rgb_speed(width, height, &rgb, 10);
            frame.delay = delay;
            encoder.write_frame(&frame)?;
            frames += 1;
        }
        policy.act(env.observation(), &mut action, &mut scratch)?;
        let outcome = env.step(&action)?;
        episode_return += outcome.reward;
        ended = outcome.done();
        steps += 1;
    }
    drop(encoder);
    write_atomically(out, &bytes).map_err(|source| VideoError::Write { path: out.to_owned(), source })?;
    Ok(Rendered { path: out.to_owned(), task, frames, steps, episode_return, episode_ended: ended })
}
