// Momentum predictor of one porous PISO step (SPEC sections 1.3 and 2.3, Eq. 3.2 / 6.2):
//
//   ddt(n U) + div(phi, U) - laplacian(nu, U) [- laplacian(nuArt, U)] [+ div(Qart)]
//       = -n grad(p) + Ksl (Up - U)
//
// with phi the superficial flux, Euler ddt(n U) = (n U - nOld U_old)/dt (n.oldTime() holds nOld,
// set in porousIcoFoam.C before this file is included), and the drag split as chosen by
// dragTreatment. The matrix is kept for the PISO correctors (pEqn.H), so the drag source and the
// artificial viscosity enter rAU = 1/A and H.

fvVectorMatrix UEqn
(
    fvm::ddt(n, U)
  + fvm::div(phi, U)
  - fvm::laplacian(nu, U)
);

if (artViscOn)
{
    if (artViscScale == "constant")
    {
        UEqn -= fvm::laplacian
        (
            dimensionedScalar("nuArt", dimViscosity, artViscC),
            U,
            "laplacian(nuArt,U)"
        );
    }
    else
    {
        // c [m2] times |div U| [1/s], with div U from the velocity at the start of the step.
        const volScalarField nuArt
        (
            "nuArt",
            dimensionedScalar("c", dimArea, artViscC)*mag(fvc::div(fvc::flux(U.oldTime())))
        );
        UEqn -= fvm::laplacian(nuArt, U, "laplacian(nuArt,U)");
    }
}

if (artViscExplicit)
{
    // Stone & Norman (1992) artificial viscous stress (SPEC section 1.8, Eq. 6.36) from the
    // start-of-step velocity U0: Qart = l2 (div U0) [grad U0 - (div U0) I/3] where div U0 < 0,
    // zero elsewhere [m2/s2]; -div(Qart) on the right, i.e. +fvc::div(Qart) in UEqn. Qart is
    // zero-gradient on the boundary (the cell value on boundary faces).
    const volTensorField gradU0(fvc::grad(U.oldTime()));
    const scalarField divU0(tr(gradU0.primitiveField()));
    volTensorField Qart
    (
        IOobject("Qart", runTime.timeName(), mesh),
        mesh,
        dimensionedTensor("Qart", sqr(dimVelocity), Zero),
        zeroGradientFvPatchTensorField::typeName
    );
    Qart.primitiveFieldRef() =
        (artViscC*neg(divU0)*divU0)*(gradU0.primitiveField() - (divU0/3.0)*tensor::I);
    Qart.correctBoundaryConditions();
    UEqn += fvc::div(Qart);
}

if (implicitDrag)
{
    UEqn += fvm::Sp(Ksl, U);
    UEqn -= Ksl*Up;
}
else
{
    UEqn -= Ksl*(Up - U.oldTime());
}

if (piso.momentumPredictor())
{
    solve(UEqn == -n*fvc::grad(p));
}
