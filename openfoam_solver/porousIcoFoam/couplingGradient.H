// Cell pressure gradient handed to the coupling (gradp, the grad p of the particle force
// -V_p grad p, SPEC section 1.5 Eq. 3.9), at the end of each PISO corrector (the last one is
// sent). A Gauss gradient (1/V) sum_f p_f Sf with the boundary values of p on boundary faces;
// internal face values (equations and reasoning in the module documentation of the native
// src/cfd/piso.rs, "Coupling gradient", which implements the same):
//
//   cellGradient: p_f = interpolate(p)                          (fvc::grad(p), Gauss linear)
//   faceFlux:     p_f = [C_P (p_P + d x_P) + C_N (p_N - d x_N)] / (C_P + C_N)
//                 C = n^2 rAU,  d = |C_N - C_P|/2 (centre-to-face distance),
//                 x = (H/n - nOld U_old/(n dt)) . Sf/|Sf| + phi_old/(n dt |Sf|)   (cell values)
//
// The faceFlux value is the face pressure of flux continuity: the pressure for which the two
// half-cell momentum balances phi/|Sf| = C_P [x_P - (p_f - p_P)/d] = C_N [x_N - (p_N - p_f)/d]
// (whose series sum is the face-flux equation of pEqn.H) hold with the same flux.
if (faceFluxCoupling)
{
    const scalar dtv = runTime.deltaTValue();
    const volVectorField hRest
    (
        HbyA/(n*rAU) - n.oldTime()*U.oldTime()/(n*runTime.deltaT())
    );
    const scalarField& phi0 = phi.oldTime().primitiveField();
    const labelUList& own = mesh.owner();
    const labelUList& nei = mesh.neighbour();
    const vectorField& Sf = mesh.Sf().primitiveField();
    const scalarField& magSf = mesh.magSf().primitiveField();
    const vectorField& centres = mesh.C().primitiveField();

    // The face pressure of one face: owner cell o (its values here), the neighbour's
    // C, hRest, n, p; the face's unit normal, centre-to-face distance, |Sf| and old flux.
    auto facePressure = [&]
    (
        label o, scalar cn, const vector& hn, scalar nn, scalar pn,
        const vector& nf, scalar d, scalar magSff, scalar phi0f
    )
    {
        const scalar q = phi0f/(dtv*magSff);
        const scalar co = n2rAU[o];
        const scalar xo = (hRest[o] & nf) + q/n[o];
        const scalar xn = (hn & nf) + q/nn;
        return (co*(p[o] + d*xo) + cn*(pn - d*xn))/(co + cn);
    };

    // Boundary faces keep the boundary values of p (interpolate(p) there).
    surfaceScalarField pf("pf", fvc::interpolate(p));
    scalarField& pfi = pf.primitiveFieldRef();
    forAll(own, facei)
    {
        const label o = own[facei];
        const label nb = nei[facei];
        pfi[facei] = facePressure
        (
            o, n2rAU[nb], hRest[nb], n[nb], p[nb],
            Sf[facei]/magSf[facei], 0.5*mag(centres[nb] - centres[o]),
            magSf[facei], phi0[facei]
        );
    }
    // The faces between two ranks of a parallel run (processor patches) are internal faces
    // of the undecomposed mesh: the same face pressure, with the neighbour cell's values
    // from the other rank (the formula is symmetric in the two cells, so both ranks agree).
    if (Pstream::parRun())
    {
        volScalarField n2rAUc("n2rAUc", n2rAU);
        n2rAUc.correctBoundaryConditions();
        volVectorField hRestc("hRestc", hRest);
        hRestc.correctBoundaryConditions();
        volScalarField nc("nc", n);
        nc.correctBoundaryConditions();
        const volScalarField& pc = p;
        forAll(mesh.boundary(), patchi)
        {
            const fvPatch& fp = mesh.boundary()[patchi];
            if (!isA<processorFvPatch>(fp)) continue;
            const labelUList& fc = fp.faceCells();
            const vectorField delta(fp.delta());
            const vectorField& Sfp = fp.Sf();
            const scalarField& magSfp = fp.magSf();
            const scalarField& phi0p = phi.oldTime().boundaryField()[patchi];
            const scalarField cnb(n2rAUc.boundaryField()[patchi].patchNeighbourField());
            const vectorField hnb(hRestc.boundaryField()[patchi].patchNeighbourField());
            const scalarField nnb(nc.boundaryField()[patchi].patchNeighbourField());
            const scalarField pnb(pc.boundaryField()[patchi].patchNeighbourField());
            scalarField& pfp = pf.boundaryFieldRef()[patchi];
            forAll(fc, k)
            {
                pfp[k] = facePressure
                (
                    fc[k], cnb[k], hnb[k], nnb[k], pnb[k],
                    Sfp[k]/magSfp[k], 0.5*mag(delta[k]), magSfp[k], phi0p[k]
                );
            }
        }
    }
    gradp = fvc::grad(pf);
}
else
{
    gradp = fvc::grad(p);
}
