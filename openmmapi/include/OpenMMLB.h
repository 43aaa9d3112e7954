#ifndef OPENMMLB_H_
#define OPENMMLB_H_

#include "FibreForces.h"
#include "FibreIntegrator.h"
#include "LBFluidForce.h"

#endif
