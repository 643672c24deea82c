#pragma once
// The one include for GL entry points in this project. libOpenGL (glvnd) exports every GL 4.5 core function, so
// the prototypes from <GL/glcorearb.h> link directly and no loader library is needed. Never include <GL/gl.h>
// next to this: it declares the legacy API and clashes with glcorearb.h.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
