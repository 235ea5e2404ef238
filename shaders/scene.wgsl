// jetflex scene shader: world-space meshes built on the CPU each frame (bases, free bodies and
// objects, smooth actuator bodies, ground plane, trail, jet plumes), lit per pixel, with a PCF-filtered directional shadow map.
//
// Everything here works in linear colour; the render target is Rgba8UnormSrgb, so the
// hardware encodes to sRGB on store. Colours written are premultiplied by alpha, so a
// transparent background composites correctly (the CPU un-premultiplies after readback).
// World units are metres, Y up.
//
// Vertex kinds (`extra.x`):
//   0: lit solid, shaded with the vertex normals (bases, free bodies, loose objects)
//   1: ground plane (grid from the world position, fades into the background)
//   2: jet plume (translucent, double sided, drawn after the opaque geometry)
//   3: actuator body (lit solid with faint grooves at the segment joints)
//   4: trail (translucent ribbon just above the ground, drawn before the plumes)
//   5: free body or loose object (box, capsule, sphere): lit like 0, shadow lookup off the
//      surface by the filter radius
//   6: static terrain (tilted ground, heightfield, steps, obstacles; its own buffers, built
//      once per run): lit with its own normals, shadowed, a grid on every face; extra.y 1 for
//      ground (fades with distance like the plane), 0 for an obstacle

struct Globals {
    view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    // xyz: eye position (m); w: 1 for an orthographic camera, 0 for perspective
    camera_pos: vec4<f32>,
    // xyz: unit view direction (eye to target); w: distance eye to target (m)
    camera_fwd: vec4<f32>,
    // xyz: unit vector pointing towards the light; w: ambient strength
    light_dir: vec4<f32>,
    // rgb: background, linear; a: 1 opaque background, 0 transparent
    background: vec4<f32>,
    // x: minor grid spacing (m), y: major grid spacing (m), z: fade start (m), w: fade end (m)
    ground: vec4<f32>,
    // rgb: grid line colour, linear; w: strength of the joint grooves on bodies
    grid_color: vec4<f32>,
    // x: 1 shadows on, 0 off; y: direct light left in full shadow; z: PCF radius (shadow-map
    // uv); w: normal offset of the lookup (m)
    shadow: vec4<f32>,
    // x: 1 where solids, terrain and plumes are drawn apart from the ground (the multisampled
    // pass of a split frame) and the ground, seen from above, would hide what lies below it;
    // y: the ground's height (m); z: width of the band at the shadow map's edge (uv) over which
    // shadows fade out, 0 for none (frames with terrain, whose shadows the map does not hold
    // everywhere: they fade out instead of ending at a line)
    clip: vec4<f32>,
};

// In the multisampled pass of a split frame the ground is not in the depth buffer: drop what
// it would have hidden (a foot pressed a little into it, a plume blowing into it).
fn below_ground(world: vec3<f32>) -> bool {
    return g.clip.x > 0.5 && world.y < g.clip.y;
}

@group(0) @binding(0) var<uniform> g: Globals;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) extra: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    // y: segment coordinate (bodies) or 0..1 along a plume or trail; z: segment count (bodies)
    // or -1..1 across a trail
    @location(3) extra: vec4<f32>,
};

@vertex
fn vs_main(in: VsIn) -> VsOut {
    var out: VsOut;
    out.clip = g.view_proj * vec4<f32>(in.position, 1.0);
    out.world = in.position;
    out.normal = in.normal;
    out.color = in.color;
    out.extra = in.extra;
    return out;
}

@vertex
fn vs_shadow(in: VsIn) -> @builtin(position) vec4<f32> {
    return g.light_view_proj * vec4<f32>(in.position, 1.0);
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

// Poisson-disc taps (unit disc) for the shadow filter; the first four are spread wide, as a
// probe: where all four agree the point is fully lit or fully shadowed and the rest are skipped.
const TAPS: array<vec2<f32>, 12> = array<vec2<f32>, 12>(
    vec2<f32>(-0.840, -0.074), vec2<f32>(0.962, -0.195), vec2<f32>(0.519, 0.767),
    vec2<f32>(0.185, -0.893), vec2<f32>(-0.326, -0.406), vec2<f32>(-0.696, 0.457),
    vec2<f32>(-0.203, 0.621), vec2<f32>(0.473, -0.480), vec2<f32>(0.507, 0.064),
    vec2<f32>(0.896, 0.412), vec2<f32>(-0.322, -0.933), vec2<f32>(-0.792, -0.598)
);

// Share of the direct light reaching `world` (1 lit, 0 fully shadowed), PCF over up to 12
// taps, each a bilinear 2x2 comparison, the shadow fading out near the map's edge where
// `g.clip.z` asks. No derivatives: safe in any control flow.
fn sun_visibility(world: vec3<f32>, n: vec3<f32>) -> f32 {
    let vis = sun_visibility_map(world, n);
    if (g.clip.z <= 0.0 || vis >= 1.0) {
        return vis;
    }
    let p = g.light_view_proj * vec4<f32>(world, 1.0);
    let uv = vec2<f32>(p.x / p.w * 0.5 + 0.5, 0.5 - p.y / p.w * 0.5);
    let inside = min(min(uv.x, uv.y), min(1.0 - uv.x, 1.0 - uv.y));
    return mix(1.0, vis, smoothstep(0.0, g.clip.z, inside));
}

// The shadow map's share of the direct light at `world` (see `sun_visibility`).
fn sun_visibility_map(world: vec3<f32>, n: vec3<f32>) -> f32 {
    if (g.shadow.x < 0.5) {
        return 1.0;
    }
    let l = g.light_dir.xyz;
    // Push the lookup off the surface, more at grazing light, to avoid acne.
    let ndl = clamp(dot(n, l), 0.0, 1.0);
    let offset = n * g.shadow.w * (1.0 + 1.5 * (1.0 - ndl));
    let p = g.light_view_proj * vec4<f32>(world + offset, 1.0);
    let ndc = p.xyz / p.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    if (any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0))) {
        return 1.0;
    }
    let depth = clamp(ndc.z, 0.0, 1.0);
    var taps = TAPS;
    var sum = 0.0;
    for (var i = 0; i < 4; i = i + 1) {
        sum = sum + textureSampleCompareLevel(shadow_map, shadow_sampler, uv + taps[i] * g.shadow.z, depth);
    }
    if (sum <= 0.0 || sum >= 4.0) {
        return sum * 0.25;
    }
    for (var i = 4; i < 12; i = i + 1) {
        sum = sum + textureSampleCompareLevel(shadow_map, shadow_sampler, uv + taps[i] * g.shadow.z, depth);
    }
    return sum / 12.0;
}

// How far a free body's or object's shadow lookup stands off its surface (m). The PCF taps
// reach `r` (the filter radius, world) from the looked-up point; on a convex surface, or a
// face the light grazes, they would find the surface itself nearer the light (self-shadowing:
// blotches on a sphere, mottled faces) unless the point stands at least `r` off it along the
// normal, so it does (plus the bilinear footprint). Lifted this far, the usual (small) normal
// offset of `sun_visibility` is moot.
fn free_lift() -> f32 {
    let m = g.light_view_proj;
    // Shadow-map uv per metre (the light's projection is orthographic and uniform in x, y).
    let uv_per_m = 0.5 * length(vec3<f32>(m[0].x, m[1].x, m[2].x));
    let filter_m = g.shadow.z / max(uv_per_m, 1e-12);
    return filter_m + g.shadow.w;
}

// How far terrain's shadow lookup stands off its surface of normal `n` (m): like a free body's
// (`free_lift`), more where the light grazes the surface. Terrain casts shadows, so its own
// faces are in the map; on a face tilted by φ from the light, the PCF taps at the filter
// radius r reach r·tan φ nearer the light, and a lift h along the normal gains h·cos φ: h =
// r·sin φ / cos² φ (at least r, at most 4r) clears them.
fn terrain_lift(n: vec3<f32>) -> f32 {
    let c = clamp(dot(n, g.light_dir.xyz), 0.2, 1.0);
    let s = sqrt(1.0 - c * c);
    return free_lift() * clamp(s / (c * c), 1.0, 4.0);
}

fn shade(base: vec3<f32>, n: vec3<f32>, v: vec3<f32>, spec_strength: f32, sun: f32) -> vec3<f32> {
    let l = g.light_dir.xyz;
    let ndl = dot(n, l);
    let direct = mix(g.shadow.y, 1.0, sun);
    let diffuse = max(ndl, 0.0) * direct;
    // Hemisphere ambient: a little brighter from the sky than from the ground.
    let hemi = mix(0.6, 1.0, n.y * 0.5 + 0.5);
    // Fill light from the opposite side so faces in shadow keep their form.
    let fill = max(dot(n, normalize(vec3<f32>(-l.x, 0.35, -l.z))), 0.0) * 0.22;
    let h = normalize(l + v);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * spec_strength * step(0.0, ndl) * direct;
    // Soft rim so silhouettes read against either background.
    let rim = pow(1.0 - clamp(dot(n, v), 0.0, 1.0), 3.0) * 0.12;
    let ambient = g.light_dir.w * hemi;
    return base * (ambient + 0.9 * diffuse + fill + rim) + vec3<f32>(spec);
}

// How far the ground at `world` has faded into the background: 0 near, 1 gone.
fn ground_fog(world: vec3<f32>) -> f32 {
    var fog_dist = length(g.camera_pos.xyz - world);
    if (g.camera_pos.w > 0.5) {
        // Orthographic: distance from the point looked at, plus the viewing distance.
        fog_dist = length(world - (g.camera_pos.xyz + g.camera_fwd.xyz * g.camera_fwd.w)) + g.camera_fwd.w;
    }
    return smoothstep(g.ground.z, g.ground.w, fog_dist);
}

fn view_vector(world: vec3<f32>) -> vec3<f32> {
    if (g.camera_pos.w > 0.5) {
        return -g.camera_fwd.xyz;
    }
    let to_eye = g.camera_pos.xyz - world;
    return to_eye / max(length(to_eye), 1e-9);
}

// One fragment entry point per pass (solids, ground, trail, plumes), each drawn with its own
// pipeline: lavapipe runs a shader's branches under a lane mask, so one shader branching on
// the vertex kind paid for every kind's shading (four shadow lookups) at every pixel.

// Bases, free bodies and objects, actuator bodies (kinds 0, 3, 5): opaque, lit, shadowed.
@fragment
fn fs_solid(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Derivatives first, in uniform control flow.
    let u = in.extra.y;
    let du = max(fwidth(u), 1e-6);
    let n0 = normalize(in.normal);
    let n = select(-n0, n0, front);
    let v = view_vector(in.world);
    let kind = i32(round(in.extra.x));
    if (below_ground(in.world)) {
        discard;
    }
    var base = in.color.rgb;
    var p = in.world;
    if (kind == 3) {
        // Faint groove at each joint between segments (not at the base or the tip).
        let joint = round(u);
        let d = abs(u - joint) / du;
        let groove = (1.0 - clamp(d - 0.4, 0.0, 1.0)) * step(0.5, joint) * step(joint, in.extra.z - 0.5);
        base = base * (1.0 - g.grid_color.w * groove);
    } else if (kind == 5 && g.shadow.x > 0.5) {
        p = p + n * free_lift();
    }
    let sun = sun_visibility(p, n);
    return vec4<f32>(shade(base, n, v, 0.22, sun), 1.0);
}

// A horizontal surface at `world` (the ground, a trail on it): `color` with the minor and major
// grid lines mixed in by the given weights, lit from above and shadowed.
fn lit_floor(world: vec3<f32>, color: vec3<f32>, minor_w: f32, major_w: f32) -> vec3<f32> {
    var base = color;
    base = mix(base, g.grid_color.rgb, minor_w);
    base = mix(base, g.grid_color.rgb, major_w);
    let up = vec3<f32>(0.0, 1.0, 0.0);
    return shade(base, up, view_vector(world), 0.0, sun_visibility(world, up));
}

// Ground (kind 1): flat colour with a subtle grid, fading into the background with distance.
@fragment
fn fs_ground(in: VsOut) -> @location(0) vec4<f32> {
    let minor = grid_lines(in.world.xz, g.ground.x, 1.0);
    let major = grid_lines(in.world.xz, g.ground.y, 1.6);
    let fog = ground_fog(in.world);
    let transparent = g.background.a < 0.5;
    if (fog >= 1.0) {
        // Fully faded: the background, without the shadow lookup.
        return select(vec4<f32>(g.background.rgb, 1.0), vec4<f32>(0.0), transparent);
    }
    let lit = lit_floor(in.world, in.color.rgb, minor * 0.3, major * 0.55);
    if (transparent) {
        // Transparent background: fade out instead of into a colour (premultiplied).
        let a = 1.0 - fog;
        return vec4<f32>(lit * a, a);
    }
    return vec4<f32>(mix(lit, g.background.rgb, fog), 1.0);
}

// Terrain (kind 6): the ground's colour and grid (extra.y = 1, fading into the background
// with distance like the plane) or an obstacle's colour with the same grid (extra.y = 0, no
// fading), lit with the mesh's normals and shadowed. The grid is projected along the world axis
// the face is most nearly perpendicular to (triplanar, one plane per triangle: the geometric
// normal from the derivatives is the same over a triangle, so a smooth heightfield's lines do
// not break inside one), so slopes, risers and the sides of obstacles all get grid lines that
// meet the ground's at the floor.
@fragment
fn fs_terrain(in: VsOut) -> @location(0) vec4<f32> {
    // Derivatives first, in uniform control flow.
    let face = abs(cross(dpdx(in.world), dpdy(in.world)));
    let sideways = select(in.world.xy, in.world.zy, face.x >= face.z);
    let q = select(sideways, in.world.xz, face.y >= face.x && face.y >= face.z);
    let minor = grid_lines(q, g.ground.x, 1.0);
    let major = grid_lines(q, g.ground.y, 1.6);
    if (below_ground(in.world)) {
        discard;
    }
    let ground = in.extra.y > 0.5;
    let fog = select(0.0, ground_fog(in.world), ground);
    let transparent = g.background.a < 0.5;
    if (fog >= 1.0) {
        return select(vec4<f32>(g.background.rgb, 1.0), vec4<f32>(0.0), transparent);
    }
    let n = normalize(in.normal);
    var base = mix(in.color.rgb, g.grid_color.rgb, minor * 0.3);
    base = mix(base, g.grid_color.rgb, major * 0.55);
    var p = in.world;
    if (g.shadow.x > 0.5) {
        p = p + n * terrain_lift(n);
    }
    let sun = sun_visibility(p, n);
    let lit = shade(base, n, view_vector(in.world), select(0.12, 0.0, ground), sun);
    if (transparent) {
        let a = 1.0 - fog;
        return vec4<f32>(lit * a, a);
    }
    return vec4<f32>(mix(lit, g.background.rgb, fog), 1.0);
}

// Trail (kind 4): lit and shadowed like the ground under it, the grid showing through, clear
// at its oldest end, anti-aliased at its edges, fading with the ground into the distance.
@fragment
fn fs_trail(in: VsOut) -> @location(0) vec4<f32> {
    let minor = grid_lines(in.world.xz, g.ground.x, 1.0);
    let major = grid_lines(in.world.xz, g.ground.y, 1.6);
    let across = in.extra.z;
    let d_across = max(fwidth(across), 1e-6);
    let lit = lit_floor(in.world, in.color.rgb, minor * 0.15, major * 0.3);
    let edge = clamp((1.0 - abs(across)) / d_across + 0.5, 0.0, 1.0);
    let a = clamp(in.color.a, 0.0, 1.0) * edge * (1.0 - ground_fog(in.world));
    return vec4<f32>(lit * a, a);
}

// Jet plume (kind 2): bright blue, mostly self-lit, dense at the nozzle, fading towards the
// open end and at the silhouette (a soft volume rather than a hard cone).
@fragment
fn fs_jet(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if (below_ground(in.world)) {
        discard;
    }
    let n0 = normalize(in.normal);
    let n = select(-n0, n0, front);
    let v = view_vector(in.world);
    let lit = shade(in.color.rgb, n, v, 0.25, 1.0);
    let rgb = mix(lit, in.color.rgb * 1.15, 0.55);
    let along = clamp(in.extra.y, 0.0, 1.0);
    let facing = abs(dot(n0, v));
    let edge = smoothstep(0.0, 0.55, facing);
    let fade = pow(1.0 - along, 1.4);
    let a = clamp(in.color.a * fade * (0.25 + 0.75 * edge), 0.0, 1.0);
    return vec4<f32>(rgb * a, a);
}
