// PISO correctors (SPEC section 2.2, Eqs. 3.A.10 / 3.A.12 and 3.A.21 / 3.A.23):
//
//   laplacian(interpolate(n^2 rAU), p) = div(phiHbyA) + (n - nOld)/dt
//   phi = phiHbyA - interpolate(n^2 rAU) snGrad(p) |Sf|       (superficial flux)
//   U   = HbyA - rAU n grad(p)                                 (interstitial velocity)
//
// with phiHbyA = flux(n HbyA) [+ interpolate(n rAU) ddtCorr(n, U, phi)]. On prescribed-velocity
// patches constrainHbyA sets HbyA = U_b, so their flux is n_b U_b . S_f.

while (piso.correct())
{
    const volScalarField rAU(1.0/UEqn.A());
    const volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));
    const surfaceScalarField n2rAUf("n2rAUf", fvc::interpolate(sqr(n)*rAU));

    surfaceScalarField phiHbyA("phiHbyA", fvc::flux(n*HbyA));
    if (ddtCorrOn)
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

    U = HbyA - rAU*n*fvc::grad(p);
    U.correctBoundaryConditions();
}
