//! Why the viewer could not open, load or draw.

use thiserror::Error;

/// What a model loader returns when it cannot load a file (any error of the caller's).
pub type LoadError = Box<dyn std::error::Error + Send + Sync>;

/// Why the viewer could not start, or stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ViewerError {
    /// The window system could not be started (no display?).
    #[error("cannot start the window system (is there a display?): {0}")]
    EventLoop(#[source] winit::error::EventLoopError),
    /// The window could not be opened.
    #[error("cannot open a window: {0}")]
    Window(#[source] winit::error::OsError),
    /// The window's drawing surface could not be made.
    #[error("cannot create a surface for the window: {0}")]
    Surface(#[source] sinew_render::wgpu::CreateSurfaceError),
    /// No adapter can draw to the window's surface.
    #[error(
        "no GPU adapter can draw to the window ({0}); on a machine without a GPU install Mesa's software drivers: `apt-get install mesa-vulkan-drivers libvulkan1` (Vulkan) or `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (OpenGL, chosen with WGPU_BACKEND=gl)"
    )]
    NoAdapter(#[source] sinew_render::wgpu::RequestAdapterError),
    /// The surface offers no format to draw in.
    #[error("the window's surface offers no format to draw in")]
    NoSurfaceFormat,
    /// The renderer failed.
    #[error(transparent)]
    Render(#[from] sinew_render::RenderError),
    /// The model cannot be played (its parts do not fit together).
    #[error("cannot play the model: {0}")]
    Rig(#[from] sinew::RigError),
    /// Posing the model failed.
    #[error("cannot pose the model: {0}")]
    Pose(#[from] sinew::JobError),
    /// The loader could not load a file (its causes follow in the source chain).
    #[error("cannot open {path}")]
    Load {
        /// The file.
        path: String,
        /// The loader's error.
        source: LoadError,
    },
}

/// `e` and every error in its source chain, joined by ": " (what the viewer's status line
/// shows).
pub fn with_causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let next = c.to_string();
        // Wrappers that print their source as their own message add nothing.
        if !text.ends_with(&next) {
            text.push_str(": ");
            text.push_str(&next);
        }
        cause = c.source();
    }
    text
}
