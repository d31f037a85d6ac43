//! Offscreen rendering with MuJoCo's own renderer (`mjv_*` builds the abstract scene,
//! `mjr_*` draws it with OpenGL) in an EGL context without a window or a display: Mesa's
//! surfaceless platform, drawn in software (llvmpipe) where there is no GPU.
//!
//! libEGL is loaded when a renderer is made, not linked: only `c2hrl render` needs it, and
//! its absence is an error that names the Debian packages. MuJoCo finds the OpenGL
//! functions itself once a context is current (its loader asks libEGL's
//! `eglGetProcAddress`, among others).

use std::ptr::NonNull;

use khronos_egl as egl;

use super::bindings::{self, mjrContext, mjrRect, mjvCamera, mjvOption, mjvScene};
use super::error::{MujocoError, guarded};
use super::{Data, Model};

/// Mesa's surfaceless EGL platform (`EGL_PLATFORM_SURFACELESS_MESA`): a context with no
/// window system; MuJoCo renders into its own offscreen framebuffer.
const PLATFORM_SURFACELESS_MESA: egl::Enum = 0x31DD;

/// Geometries the abstract scene can hold (MuJoCo's samples use 1,000–2,000; the six tasks
/// have under 30).
const MAX_GEOMS: i32 = 2_000;

/// Why a renderer cannot be made or cannot draw.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "cannot load libEGL ({0}); offscreen rendering needs Mesa's EGL: \
         apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri (scripts/setup.sh installs them)"
    )]
    NoEgl(String),
    #[error("EGL: {what} failed ({error}); is Mesa's EGL installed (libegl-mesa0, libgl1-mesa-dri)?")]
    Egl { what: &'static str, error: String },
    #[error("rendering: {0}")]
    Mujoco(#[from] MujocoError),
    #[error("the frame size {width}x{height} is not between 16x16 and 4096x4096")]
    Size { width: usize, height: usize },
}

/// Where the camera looks: it follows a body from a distance, the way Gymnasium's
/// `DEFAULT_CAMERA_CONFIG` of each task does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub track_body: usize,
    pub distance: f64,
    pub elevation: f64,
    pub azimuth: f64,
}

/// An EGL context with MuJoCo's scene and rendering context for one model, and the frame
/// buffer its pixels are read into.
pub struct Renderer {
    egl: egl::DynamicInstance<egl::EGL1_5>,
    display: egl::Display,
    context: egl::Context,
    /// The model the rendering context was made for: loaded afresh so that its offscreen
    /// buffer can be sized to the frame (the simulation's model is never changed, TASKS.md §1).
    model: Model,
    scene: Box<mjvScene>,
    gl: Box<mjrContext>,
    option: Box<mjvOption>,
    camera: Box<mjvCamera>,
    width: usize,
    height: usize,
    /// Whether the camera has looked at its body yet (see [`Renderer::draw`]).
    aimed: bool,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

fn egl_error(what: &'static str) -> impl FnOnce(egl::Error) -> RenderError {
    move |error| RenderError::Egl { what, error: error.to_string() }
}

impl Renderer {
    /// A renderer of `width × height` frames of the model in the MJCF file `path` (the
    /// file the simulated model was loaded from), seen by `camera`.
    pub fn new(
        path: &std::path::Path,
        width: usize,
        height: usize,
        camera: Camera,
    ) -> Result<Self, RenderError> {
        if !(16..=4096).contains(&width) || !(16..=4096).contains(&height) {
            return Err(RenderError::Size { width, height });
        }
        // SAFETY: libEGL.so.1 is the Khronos EGL ABI (libglvnd's dispatcher on Debian).
        let egl = unsafe { egl::DynamicInstance::<egl::EGL1_5>::load_required() }
            .map_err(|e| RenderError::NoEgl(e.to_string()))?;
        // SAFETY: the surfaceless platform takes no native display.
        let display = unsafe {
            egl.get_platform_display(PLATFORM_SURFACELESS_MESA, egl::DEFAULT_DISPLAY, &[egl::ATTRIB_NONE])
        }
        .map_err(egl_error("eglGetPlatformDisplay(surfaceless)"))?;
        egl.initialize(display).map_err(egl_error("eglInitialize"))?;
        // EGL_SURFACE_TYPE defaults to windows, which the surfaceless platform has none of.
        let attributes = [
            egl::SURFACE_TYPE,
            egl::PBUFFER_BIT,
            egl::RED_SIZE,
            8,
            egl::GREEN_SIZE,
            8,
            egl::BLUE_SIZE,
            8,
            egl::DEPTH_SIZE,
            24,
            egl::RENDERABLE_TYPE,
            egl::OPENGL_BIT,
            egl::NONE,
        ];
        let config =
            egl.choose_first_config(display, &attributes).map_err(egl_error("eglChooseConfig"))?.ok_or(
                RenderError::Egl { what: "eglChooseConfig", error: "no RGB8/depth-24 OpenGL config".into() },
            )?;
        egl.bind_api(egl::OPENGL_API).map_err(egl_error("eglBindAPI(OpenGL)"))?;
        let context =
            egl.create_context(display, config, None, &[egl::NONE]).map_err(egl_error("eglCreateContext"))?;
        egl.make_current(display, None, None, Some(context)).map_err(egl_error("eglMakeCurrent"))?;

        let model = Model::load(path)?;
        let raw = model.as_ptr().cast_mut();
        // SAFETY: `model` was just loaded and is owned here alone; only its offscreen buffer
        // size (read by mjr_makeContext) changes.
        unsafe {
            (*raw).vis.global.offwidth = width as i32;
            (*raw).vis.global.offheight = height as i32;
        }
        let mut renderer = Self {
            egl,
            display,
            context,
            model,
            // SAFETY: all-zero bytes are the "not yet made" state of these plain C structs,
            // which the mjv_default*/mjr_default* calls below then initialise.
            scene: Box::new(unsafe { std::mem::zeroed() }),
            gl: Box::new(unsafe { std::mem::zeroed() }),
            option: Box::new(unsafe { std::mem::zeroed() }),
            camera: Box::new(unsafe { std::mem::zeroed() }),
            width,
            height,
            aimed: false,
        };
        let m = renderer.model.as_ptr();
        let (scene, gl, option, cam) = (
            &raw mut *renderer.scene,
            &raw mut *renderer.gl,
            &raw mut *renderer.option,
            &raw mut *renderer.camera,
        );
        guarded("mjr_makeContext", || {
            // SAFETY: every pointer is to a live, exclusively owned struct; the EGL context
            // is current on this thread; `m` outlives the scene and context (both freed in
            // drop, before the model).
            unsafe {
                bindings::mjv_defaultOption(option);
                bindings::mjv_defaultCamera(cam);
                bindings::mjv_defaultScene(scene);
                bindings::mjv_makeScene(m, scene, MAX_GEOMS);
                bindings::mjr_defaultContext(gl);
                bindings::mjr_makeContext(m, gl, bindings::mjtFontScale__mjFONTSCALE_100 as i32);
                bindings::mjr_setBuffer(bindings::mjtFramebuffer__mjFB_OFFSCREEN as i32, gl);
            }
        })?;
        if renderer.gl.currentBuffer != bindings::mjtFramebuffer__mjFB_OFFSCREEN as i32 {
            return Err(RenderError::Egl {
                what: "mjr_setBuffer(offscreen)",
                error: "the OpenGL context has no offscreen framebuffer".into(),
            });
        }
        let c = &mut *renderer.camera;
        c.type_ = bindings::mjtCamera__mjCAMERA_TRACKING as i32;
        c.trackbodyid = camera.track_body as i32;
        (c.distance, c.elevation, c.azimuth) = (camera.distance, camera.elevation, camera.azimuth);
        Ok(renderer)
    }

    /// Frame size in pixels.
    #[must_use]
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Draws the state in `data` and writes its pixels into `rgb` (row-major, top row first,
    /// 3 bytes per pixel).
    pub fn draw(&mut self, data: &mut Data, rgb: &mut Vec<u8>) -> Result<(), RenderError> {
        self.egl
            .make_current(self.display, None, None, Some(self.context))
            .map_err(egl_error("eglMakeCurrent"))?;
        let (w, h) = (self.width, self.height);
        rgb.resize(w * h * 3, 0);
        let viewport = mjrRect { left: 0, bottom: 0, width: w as i32, height: h as i32 };
        let (m, d) = (data.model().as_ptr(), data.as_mut_ptr());
        if !self.aimed {
            // A tracking camera moves its look-at point only part of the way to the body at
            // each update (a smoothing filter); start it on the body so that the first frames
            // show it too.
            let body = usize::try_from(self.camera.trackbodyid).unwrap_or(0);
            // SAFETY: `d` is live, and subtree_com holds 3 numbers per body of its model.
            let com = unsafe { std::slice::from_raw_parts((*d).subtree_com.add(3 * body), 3) };
            self.camera.lookat.copy_from_slice(com);
            self.aimed = true;
        }
        let (scene, gl, option, cam) =
            (&raw mut *self.scene, &raw const *self.gl, &raw const *self.option, &raw mut *self.camera);
        let pixels = NonNull::new(rgb.as_mut_ptr()).ok_or(RenderError::Size { width: w, height: h })?;
        guarded("mjr_render", || {
            // SAFETY: the scene and context were made for a model loaded from the same file
            // as `data`'s; `pixels` holds w·h·3 bytes; the context is current.
            unsafe {
                bindings::mjv_updateScene(
                    m,
                    d,
                    option,
                    std::ptr::null(),
                    cam,
                    bindings::mjtCatBit__mjCAT_ALL as i32,
                    scene,
                );
                bindings::mjr_render(viewport, scene, gl);
                bindings::mjr_readPixels(pixels.as_ptr(), std::ptr::null_mut(), viewport, gl);
            }
        })?;
        // OpenGL's rows start at the bottom.
        let row = w * 3;
        for y in 0..h / 2 {
            let (top, bottom) = rgb.split_at_mut((h - 1 - y) * row);
            top[y * row..(y + 1) * row].swap_with_slice(&mut bottom[..row]);
        }
        Ok(())
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.egl.make_current(self.display, None, None, Some(self.context));
        // SAFETY: both were made in `new` and are freed once, before the model they use.
        unsafe {
            bindings::mjr_freeContext(&raw mut *self.gl);
            bindings::mjv_freeScene(&raw mut *self.scene);
        }
        let _ = self.egl.make_current(self.display, None, None, None);
        let _ = self.egl.destroy_context(self.display, self.context);
        let _ = self.egl.terminate(self.display);
    }
}
