//! From plain slices to vtkio's data model, and from the model to the bytes of an XML file.
//!
//! Every array is written as Float64 (or an integer type) in little-endian binary, base64
//! encoded inside its `DataArray` (`format="binary"`, UInt64 size headers, no compression),
//! which every VTK XML reader since VTK 6 (ParaView 4) reads.

use std::path::Path;

use vtkio::model::{
    Attribute, ByteOrder, DataArray, DataSet, ElementType, IOBuffer, PolyDataPiece, Version, Vtk,
};

use super::error::VtkError;

/// How an array is marked in the file: ParaView's default colouring (`Scalars`), the
/// default glyph orientation (`Vectors`), or neither.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    ActiveScalars,
    ActiveVectors,
    Plain,
}

/// A named array of scalars.
pub(super) fn scalars(name: &str, values: IOBuffer, role: Role) -> Attribute {
    let elem = match role {
        Role::ActiveScalars => ElementType::Scalars {
            num_comp: 1,
            lookup_table: None,
        },
        _ => ElementType::Generic(1),
    };
    Attribute::DataArray(DataArray {
        name: name.to_string(),
        elem,
        data: values,
    })
}

/// A named array of 3-vectors, components in x, y, z order.
pub(super) fn vectors(name: &str, values: &[[f64; 3]], role: Role) -> Attribute {
    let elem = match role {
        Role::ActiveVectors => ElementType::Vectors,
        _ => ElementType::Generic(3),
    };
    Attribute::DataArray(DataArray {
        name: name.to_string(),
        elem,
        data: IOBuffer::F64(flatten(values)),
    })
}

/// `[[x, y, z], ...]` as `[x0, y0, z0, x1, ...]`.
pub(super) fn flatten(values: &[[f64; 3]]) -> Vec<f64> {
    values.iter().flatten().copied().collect()
}

/// Check that `array` has `expected` entries.
pub(super) fn check_len(
    path: &Path,
    array: &'static str,
    found: usize,
    expected: usize,
    per: &'static str,
) -> Result<(), VtkError> {
    if found == expected {
        Ok(())
    } else {
        Err(VtkError::Length {
            path: path.to_path_buf(),
            array,
            found,
            expected,
            per,
        })
    }
}

/// The XML file of a data set, as bytes.
pub(super) fn xml_bytes(path: &Path, title: &str, data: DataSet) -> Result<Vec<u8>, VtkError> {
    let vtk = Vtk {
        // Format 1.0 (the first with the `header_type` attribute vtkio writes).
        version: Version::new_xml(1, 0),
        byte_order: ByteOrder::LittleEndian,
        title: title.to_string(),
        file_path: None,
        data,
    };
    let mut out = Vec::new();
    out.extend_from_slice(b"<?xml version=\"1.0\"?>\n");
    vtk.write_xml(&mut out).map_err(|source| VtkError::Encode {
        path: path.to_path_buf(),
        source,
    })?;
    out.push(b'\n');
    Ok(out)
}

/// The XML file of a one-piece poly data set, as bytes.
///
/// vtkio leaves out a zero `NumberOfPoints` attribute, which VTK's reader requires ("Piece
/// 0 is missing its NumberOfPoints attribute"), so it is put back for an empty piece.
pub(super) fn poly_data_bytes(
    path: &Path,
    title: &str,
    piece: PolyDataPiece,
) -> Result<Vec<u8>, VtkError> {
    let empty = piece.num_points() == 0;
    let mut bytes = xml_bytes(path, title, DataSet::inline(piece))?;
    if empty {
        let tag = b"<Piece";
        if let Some(at) = bytes.windows(tag.len()).position(|w| w == tag) {
            let rest = &bytes[at..];
            let end = rest.iter().position(|&b| b == b'>').unwrap_or(rest.len());
            let has = rest[..end]
                .windows(b"NumberOfPoints=".len())
                .any(|w| w == b"NumberOfPoints=");
            if !has {
                let insert = at + tag.len();
                bytes.splice(insert..insert, *b" NumberOfPoints=\"0\"");
            }
        }
    }
    Ok(bytes)
}
