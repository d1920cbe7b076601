// The primary rays through the pixel centres. Twin: lumivol_core::camera.

// Twin: lumivol_core::camera::CameraFrame::ray.
fn camera_ray_dir(x: u32, y: u32) -> vec3f {
    let w = f32(scene.width);
    let h = f32(scene.height);
    let aspect = w / h;
    let u = ((f32(x) + 0.5) / w * 2.0 - 1.0) * scene.tan_half_fov * aspect;
    let v = (1.0 - (f32(y) + 0.5) / h * 2.0) * scene.tan_half_fov;
    return normalize(scene.cam_forward + u * scene.cam_right + v * scene.cam_up);
}
