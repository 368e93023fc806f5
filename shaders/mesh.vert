#version 450
// Mesh triangles: float positions relative to the model's centre, a camera-relative model-view
// per view (formed in double, so a model at 5e6 m is as steady as the points) and the reverse-Z
// projection. Single pass (uSinglePass): instance 0 is the left eye, 1 the right, side by side in
// a double-wide target, clipped at the inner border as the points are.

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inUv;

layout(location = 0) uniform mat4 uModelView[2];
layout(location = 2) uniform mat4 uProjection[2];
/** 1: both eyes in one instanced draw into a double-wide target; 0: one view per draw. */
layout(location = 4) uniform int uSinglePass;

/** Eye-space position and normal (the head light is at the eye). */
layout(location = 0) out vec3 vEyePosition;
layout(location = 1) out vec3 vNormal;
layout(location = 2) out vec2 vUv;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_ClipDistance[1];
};

void main() {
    const int eye = uSinglePass != 0 ? gl_InstanceID : 0;
    const vec4 eyePosition = uModelView[eye] * vec4(inPosition, 1.0);
    vec4 clip = uProjection[eye] * eyePosition;
    if (uSinglePass != 0) {
        gl_ClipDistance[0] = eye == 0 ? clip.w - clip.x : clip.w + clip.x;
        clip.x = 0.5 * clip.x + (eye == 0 ? -0.5 : 0.5) * clip.w;
    } else {
        gl_ClipDistance[0] = 1.0;
    }
    gl_Position = clip;
    vEyePosition = eyePosition.xyz;
    // Placements scale uniformly, so the model-view's linear part keeps normals' directions.
    vNormal = mat3(uModelView[eye]) * inNormal;
    vUv = inUv;
}
