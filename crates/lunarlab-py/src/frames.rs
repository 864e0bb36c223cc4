//! `render_mode="rgb_array"`: one renderer per environment, fed every step,
//! and its frames as gymnasium's (400, 600, 3) uint8 arrays.

use lunarlab_env::{EnvError, LunarLander};
use lunarlab_render::Renderer;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors;

/// A renderer for `rgb_array`, none without a render mode; other modes are
/// refused.
pub(crate) fn renderer_for(render_mode: Option<&str>) -> PyResult<Option<Renderer>> {
    match render_mode {
        None => Ok(None),
        Some("rgb_array") => Ok(Some(Renderer::new())),
        Some(other) => Err(errors::value_error(format!(
            "render_mode {other:?} is not supported: use None or \"rgb_array\" \
             (gymnasium.make(..., render_mode=\"human\") shows rgb_array frames in a window)"
        ))),
    }
}

/// Moves the renderer's exhaust particles on to the environment's latest
/// step (it starts afresh by itself when an episode starts).
pub(crate) fn follow(renderer: &mut Renderer, env: &LunarLander) {
    if let Some(scene) = env.scene() {
        renderer.update(&scene);
    }
}

/// The environment's current frame; before the first reset there is none.
pub(crate) fn frame<'py>(
    py: Python<'py>,
    renderer: &Renderer,
    env: &LunarLander,
) -> PyResult<Bound<'py, PyAny>> {
    let scene = env
        .scene()
        .ok_or_else(|| errors::env_error(py, EnvError::StepBeforeReset))?;
    let frame = renderer.render(&scene);
    let (width, height) = (frame.width() as usize, frame.height() as usize);
    Ok(PyArray1::from_vec(py, frame.into_rgb())
        .reshape([height, width, 3])?
        .into_any())
}
