#ifndef OPENMMLB_H_
#define OPENMMLB_H_

#include "FibreIntegrator.h"
#include "LBFluidForce.h"

#endif
