// jetflex scene shader: instanced boxes, cones and the ground plane, lit per pixel.
//
// Everything here works in linear colour; the render target is Rgba8UnormSrgb, so the
// hardware encodes to sRGB on store. World units are metres, Y up.
//
// Instance kinds (instance `center_kind.w`):
//   0: lit solid (bases, segments)
//   1: ground plane (grid computed from the world position, fades into the background)
//   2: jet cone (translucent, double sided)
//   3: shadow of a box on the ground: the box flattened onto the ground plane along the light,
//      shaded as darkened ground (opaque, so overlapping shadows never darken twice)

struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: eye position (m)
    camera_pos: vec4<f32>,
    // xyz: unit vector pointing towards the light; w: ambient strength
    light_dir: vec4<f32>,
    // rgb: background, linear
    background: vec4<f32>,
    // x: minor grid spacing (m), y: major grid spacing (m), z: fade start (m), w: fade end (m)
    ground: vec4<f32>,
    // x: ground height y (m); y: direct light left in shadow (0..1);
    // z: fraction of the way to the eye that shadows are pulled, so they win the depth test
    shadow: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // xyz: world centre (m); w: kind
    @location(2) center_kind: vec4<f32>,
    // unit quaternion (x, y, z, w)
    @location(3) rotation: vec4<f32>,
    // xyz: per-axis scale of the unit mesh (m), never zero
    @location(4) scale: vec4<f32>,
    // rgb: linear colour; a: opacity
    @location(5) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    // y of the unit mesh: 0 at the cone's apex, 1 at its open end
    @location(3) local_y: f32,
    @location(4) @interpolate(flat) kind: f32,
};

fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

@vertex
fn vs_main(in: VsIn) -> VsOut {
    var out: VsOut;
    var world = in.center_kind.xyz + quat_rotate(in.rotation, in.position * in.scale.xyz);
    let kind = i32(round(in.center_kind.w));
    if (kind == 3) {
        // Planar shadow: slide the point along the light onto the ground, then pull it a
        // little towards the eye along the view ray (same pixel, slightly nearer).
        let l = g.light_dir.xyz;
        let height = max(world.y - g.shadow.x, 0.0);
        world = world - l * (height / max(l.y, 1e-3));
        world.y = g.shadow.x;
        world = world + (g.camera_pos.xyz - world) * g.shadow.z;
    }
    out.clip = g.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    // Normals transform with the inverse transpose of rotation * scale: rotation * scale^-1.
    out.normal = quat_rotate(in.rotation, in.normal / in.scale.xyz);
    out.color = in.color;
    out.local_y = in.position.y;
    out.kind = in.center_kind.w;
    return out;
}

// Anti-aliased grid lines every `spacing` metres in world XZ: 1 on a line, 0 between lines.
// Called in uniform control flow (it uses derivatives).
fn grid_lines(p: vec2<f32>, spacing: f32, width_px: f32) -> f32 {
    let c = p / spacing;
    let w = max(fwidth(c), vec2<f32>(1e-7));
    let d = abs(fract(c - 0.5) - 0.5) / w;
    let line = vec2<f32>(1.0) - clamp(d - vec2<f32>((width_px - 1.0) * 0.5), vec2<f32>(0.0), vec2<f32>(1.0));
    // Fade each family of lines out where its cells shrink to a few pixels (avoids moiré near
    // the horizon). Per axis: a fade on max(w.x, w.y) would draw its V-shaped contour.
    let fade = vec2<f32>(1.0) - smoothstep(vec2<f32>(0.12), vec2<f32>(0.35), w);
    let l = line * fade;
    return max(l.x, l.y);
}

fn shade(base: vec3<f32>, n: vec3<f32>, v: vec3<f32>, spec_strength: f32, direct: f32) -> vec3<f32> {
    let l = g.light_dir.xyz;
    let ndl = dot(n, l);
    let diffuse = max(ndl, 0.0) * direct;
    // Hemisphere ambient: a little brighter from the sky than from the ground.
    let hemi = mix(0.55, 1.0, n.y * 0.5 + 0.5);
    // Fill light from the opposite side so faces in shadow keep their form.
    let fill = max(dot(n, normalize(vec3<f32>(-l.x, 0.3, -l.z))), 0.0) * 0.18;
    let h = normalize(l + v);
    let spec = pow(max(dot(n, h), 0.0), 48.0) * spec_strength * step(0.0, ndl) * direct;
    let ambient = g.light_dir.w * hemi;
    return base * (ambient + 0.85 * diffuse + fill) + vec3<f32>(spec);
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Derivative-based work first, in uniform control flow.
    let minor = grid_lines(in.world.xz, g.ground.x, 1.0);
    let major = grid_lines(in.world.xz, g.ground.y, 1.6);

    let n0 = normalize(in.normal);
    let n = select(-n0, n0, front);
    let to_eye = g.camera_pos.xyz - in.world;
    let dist = length(to_eye);
    let v = to_eye / max(dist, 1e-9);
    let kind = i32(round(in.kind));

    if (kind == 1 || kind == 3) {
        // Ground: light grey with a subtle grid, fading into the background with distance.
        var base = in.color.rgb;
        base = mix(base, base * 0.72, minor * 0.55);
        base = mix(base, base * 0.55, major * 0.75);
        let direct = select(1.0, g.shadow.y, kind == 3);
        let up = vec3<f32>(0.0, 1.0, 0.0);
        let lit = shade(base, up, v, 0.0, direct);
        let fog = smoothstep(g.ground.z, g.ground.w, dist);
        return vec4<f32>(mix(lit, g.background.rgb, fog), 1.0);
    }
    if (kind == 2) {
        // Jet: bright blue, partly self-lit, denser at the nozzle and at grazing angles.
        let lit = shade(in.color.rgb, n, v, 0.35, 1.0);
        let rgb = mix(lit, in.color.rgb, 0.45);
        let rim = 1.0 - abs(dot(n, v));
        let along = clamp(in.local_y, 0.0, 1.0);
        let a = clamp(in.color.a * (0.55 + 0.45 * rim) * (1.0 - 0.55 * along), 0.0, 1.0);
        return vec4<f32>(rgb, a);
    }
    return vec4<f32>(shade(in.color.rgb, n, v, 0.22, 1.0), 1.0);
}
