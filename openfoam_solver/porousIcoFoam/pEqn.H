// PISO correctors (SPEC section 2.2, Eqs. 3.A.10 / 3.A.12 and 3.A.21 / 3.A.23), in one of two
// pressure-velocity couplings (transportProperties pressureVelocityCoupling):
//
// faceFlux (default): the face-consistent scheme (equations and reasoning in the module
// documentation of the native src/cfd/piso.rs, which implements the same)
//   C       = n^2 rAU,   Cf = 1/interpolate(1/C)             (harmonic face conductance)
//   phiHbyA = Cf [interpolate(H/n - nOld U_old/(n dt)) . Sf + interpolate(1/n) phi_old/dt]
//             with H = HbyA/rAU: the time-derivative part of H is carried by the old face
//             flux (ddtCorr is not applied); on fixed-velocity patches n_b U_b . Sf
//   laplacian(Cf, p) = div(phiHbyA) + (n - nOld)/dt
//   phi     = phiHbyA - Cf snGrad(p) |Sf|                     (superficial flux)
//   U       = reconstruct(phi)/n                               (interstitial velocity)
//
// cellGradient: the source's icoFoam form
//   phiHbyA = interpolate(n HbyA) . Sf [+ interpolate(n rAU) ddtCorr(n, U, phi)]
//             (ddtCorr(n, U, phi) is zero on every boundary patch: its coupling
//             coefficient is taken on nOld*U_old, whose patches are all calculated)
//   laplacian(interpolate(n^2 rAU), p) = div(phiHbyA) + (n - nOld)/dt
//   phi     = phiHbyA - interpolate(n^2 rAU) snGrad(p) |Sf|
//   U       = HbyA - rAU n grad(p)
//
// On prescribed-velocity patches constrainHbyA sets HbyA = U_b, so their flux is n_b U_b . Sf
// in both schemes.
//
// Each corrector ends with the cell pressure gradient of the coupling (couplingGradient.H):
// Gauss linear in cellGradient, face pressures of flux continuity in faceFlux.

while (piso.correct())
{
    const volScalarField rAU(1.0/UEqn.A());
    const volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));
    const volScalarField n2rAU("n2rAU", sqr(n)*rAU);

    surfaceScalarField n2rAUf("n2rAUf", fvc::interpolate(n2rAU));
    surfaceScalarField phiHbyA("phiHbyA", fvc::flux(n*HbyA));
    if (faceFluxCoupling)
    {
        const dimensionedScalar dt(runTime.deltaT());
        n2rAUf = 1.0/fvc::interpolate(1.0/n2rAU);
        phiHbyA = n2rAUf*
        (
            fvc::flux(HbyA/(n*rAU) - n.oldTime()*U.oldTime()/(n*dt))
          + fvc::interpolate(1.0/n)*phi.oldTime()/dt
        );
        // Fixed-velocity patches (HbyA = U_b there): the condition's flux n_b U_b . Sf.
        forAll(phiHbyA.boundaryField(), patchi)
        {
            if (!U.boundaryField()[patchi].assignable())
            {
                phiHbyA.boundaryFieldRef()[patchi] =
                    n.boundaryField()[patchi]
                   *(U.boundaryField()[patchi] & mesh.Sf().boundaryField()[patchi]);
            }
        }
    }
    else if (ddtCorrOn)
    {
        phiHbyA += fvc::interpolate(n*rAU)*fvc::ddtCorr(n, U, phi);
    }

    adjustPhi(phiHbyA, U, p);

    while (piso.correctNonOrthogonal())
    {
        fvScalarMatrix pEqn
        (
            fvm::laplacian(n2rAUf, p) == fvc::div(phiHbyA) + dndt
        );

        pEqn.setReference(pRefCell, pRefValue);

        pEqn.solve(mesh.solver(p.select(piso.finalInnerIter())));

        if (piso.finalNonOrthogonalIter())
        {
            phi = phiHbyA - pEqn.flux();
        }
    }

    if (faceFluxCoupling)
    {
        U = fvc::reconstruct(phi)/n;
    }
    else
    {
        U = HbyA - rAU*n*fvc::grad(p);
    }
    U.correctBoundaryConditions();

    #include "couplingGradient.H"
}
