//! `apo lsp`: the language server for skill programs, over stdin and stdout (the `lsp-server`
//! scaffold and the `lsp-types` protocol types).
//!
//! It owns the protocol side only: the diagnostics are `apo check`'s, from the same code
//! ([`crate::check::check_text`]), converted from their miette form; the formatting is
//! `apo fmt`'s. Requests are answered one at a time on one thread. A request that cannot be
//! answered (bad parameters, an unknown document, a program that does not parse where a tree
//! is needed) gets an LSP error; a handler that panics gets an internal error and the server
//! goes on.

pub mod completion;
pub mod diagnostics;
pub mod hover;
pub mod library;
pub mod lookup;
pub mod navigation;
pub mod text;
pub mod transport;
pub mod workspace;

use std::panic::{catch_unwind, AssertUnwindSafe};

use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types::notification::{
    DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument, DidSaveTextDocument,
    LogMessage, Notification as _, PublishDiagnostics,
};
use lsp_types::request::{
    Completion, DocumentSymbolRequest, Formatting, GotoDefinition, HoverRequest, InlayHintRequest,
    References, Request as _,
};
use lsp_types::{
    CompletionResponse, DocumentSymbolResponse, GotoDefinitionResponse, Hover, HoverContents,
    HoverProviderCapability, InitializeResult, LogMessageParams, MarkupContent, MarkupKind,
    MessageType, OneOf, Position, PublishDiagnosticsParams, Range, ServerCapabilities, ServerInfo,
    TextDocumentSyncCapability, TextDocumentSyncKind, TextEdit, Uri,
};
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::lang::format_source;

use text::apply_change;
use workspace::{Document, SceneCache, Workspace};

/// Why the server stopped other than by `shutdown` and `exit`.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ServerError {
    #[error("the language server's connection failed: {0}")]
    #[diagnostic(
        code(apo::lsp::protocol),
        help("`apo lsp` speaks the Language Server Protocol on stdin and stdout; start it from an editor (docs/editor.md)")
    )]
    Protocol(String),
    #[error("the language server could not write its output: {0}")]
    #[diagnostic(code(apo::lsp::io), help("the editor closed the server's stdout"))]
    Io(#[from] std::io::Error),
}

impl From<lsp_server::ProtocolError> for ServerError {
    fn from(error: lsp_server::ProtocolError) -> Self {
        ServerError::Protocol(error.to_string())
    }
}

/// What the server offers.
pub fn capabilities() -> ServerCapabilities {
    ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Kind(
            TextDocumentSyncKind::INCREMENTAL,
        )),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        completion_provider: Some(lsp_types::CompletionOptions {
            // After `->`, the states; words complete as they are typed.
            trigger_characters: Some(vec![">".into()]),
            ..lsp_types::CompletionOptions::default()
        }),
        document_formatting_provider: Some(OneOf::Left(true)),
        document_symbol_provider: Some(OneOf::Left(true)),
        inlay_hint_provider: Some(OneOf::Left(true)),
        ..ServerCapabilities::default()
    }
}

/// Serves on stdin and stdout until `shutdown` and `exit` (or the end of input).
pub fn run_stdio(tolerance: Option<f64>) -> Result<(), ServerError> {
    let (connection, threads) = transport::stdio();
    let served = serve(&connection, SceneCache::new(tolerance));
    drop(connection);
    threads.join()?;
    served
}

/// Runs the initialize handshake, then answers messages until `shutdown` and `exit`.
pub fn serve(connection: &Connection, scenes: SceneCache) -> Result<(), ServerError> {
    let result = InitializeResult {
        capabilities: capabilities(),
        server_info: Some(ServerInfo {
            name: "apo".to_string(),
            version: Some(env!("CARGO_PKG_VERSION").to_string()),
        }),
    };
    let result = serde_json::to_value(result).map_err(|e| ServerError::Protocol(e.to_string()))?;
    let (id, _params) = connection.initialize_start()?;
    connection.initialize_finish(id, result)?;
    let mut server = Server {
        connection,
        workspace: Workspace::new(scenes),
    };
    for message in &connection.receiver {
        match message {
            Message::Request(request) => {
                if connection.handle_shutdown(&request)? {
                    return Ok(());
                }
                server.request(request);
            }
            Message::Notification(notification) if notification.method == "exit" => return Ok(()),
            Message::Notification(notification) => server.notification(notification),
            Message::Response(_) => {}
        }
    }
    Ok(())
}

/// An LSP error for a request.
struct Failure {
    code: ErrorCode,
    message: String,
}

impl Failure {
    fn new(code: ErrorCode, message: impl Into<String>) -> Failure {
        Failure {
            code,
            message: message.into(),
        }
    }
}

fn params<P: DeserializeOwned>(value: Value, method: &str) -> Result<P, Failure> {
    serde_json::from_value(value).map_err(|error| {
        Failure::new(
            ErrorCode::InvalidParams,
            format!("invalid parameters for {method}: {error}"),
        )
    })
}

fn to_value(value: impl serde::Serialize) -> Result<Value, Failure> {
    serde_json::to_value(value)
        .map_err(|error| Failure::new(ErrorCode::InternalError, error.to_string()))
}

struct Server<'c> {
    connection: &'c Connection,
    workspace: Workspace,
}

impl Server<'_> {
    fn send(&self, message: impl Into<Message>) {
        // The writer thread ends only when the client is gone; nothing is left to tell then.
        let _ = self.connection.sender.send(message.into());
    }

    fn log(&self, kind: MessageType, message: String) {
        self.send(Notification::new(
            LogMessage::METHOD.to_string(),
            LogMessageParams { typ: kind, message },
        ));
    }

    fn request(&mut self, request: Request) {
        let Request { id, method, params } = request;
        let answer = catch_unwind(AssertUnwindSafe(|| self.answer(&method, params)))
            .unwrap_or_else(|_| {
                Err(Failure::new(
                    ErrorCode::InternalError,
                    format!("apo lsp failed on {method}; the server goes on (please report this)"),
                ))
            });
        self.send(match answer {
            Ok(value) => Response::new_ok(id, value),
            Err(failure) => Response::new_err(id, failure.code as i32, failure.message),
        });
    }

    fn document(&mut self, uri: &Uri) -> Result<(&Document, &SceneCache), Failure> {
        self.workspace
            .document(uri)
            .map_err(|why| Failure::new(ErrorCode::InvalidParams, why))
    }

    /// The document, the scene cache and the byte offset of a position parameter.
    fn at(
        &mut self,
        uri: &Uri,
        position: Position,
    ) -> Result<(&Document, &SceneCache, usize), Failure> {
        let (document, scenes) = self.document(uri)?;
        let offset = document.lines.offset(&document.text, position);
        Ok((document, scenes, offset))
    }

    fn answer(&mut self, method: &str, value: Value) -> Result<Value, Failure> {
        match method {
            HoverRequest::METHOD => {
                let params: lsp_types::HoverParams = params(value, method)?;
                let at = params.text_document_position_params;
                let (document, scenes, offset) = self.at(&at.text_document.uri, at.position)?;
                let found = hover::hover(document, scenes, offset);
                to_value(found.map(|(text, span)| Hover {
                    contents: HoverContents::Markup(MarkupContent {
                        kind: MarkupKind::Markdown,
                        value: text,
                    }),
                    range: Some(document.lines.range(&document.text, span)),
                }))
            }
            GotoDefinition::METHOD => {
                let params: lsp_types::GotoDefinitionParams = params(value, method)?;
                let at = params.text_document_position_params;
                let (document, _, offset) = self.at(&at.text_document.uri, at.position)?;
                to_value(
                    navigation::definition(document, offset).map(GotoDefinitionResponse::Scalar),
                )
            }
            References::METHOD => {
                let params: lsp_types::ReferenceParams = params(value, method)?;
                let at = params.text_document_position;
                let (document, _, offset) = self.at(&at.text_document.uri, at.position)?;
                to_value(navigation::find_references(
                    document,
                    offset,
                    params.context.include_declaration,
                ))
            }
            Completion::METHOD => {
                let params: lsp_types::CompletionParams = params(value, method)?;
                let at = params.text_document_position;
                let (document, _, offset) = self.at(&at.text_document.uri, at.position)?;
                to_value(CompletionResponse::Array(completion::complete(
                    document, offset,
                )))
            }
            Formatting::METHOD => {
                let params: lsp_types::DocumentFormattingParams = params(value, method)?;
                let (document, _) = self.document(&params.text_document.uri)?;
                let formatted = format_source(&document.path.display().to_string(), &document.text)
                    .map_err(|report| {
                        Failure::new(
                            ErrorCode::RequestFailed,
                            format!(
                                "the program does not parse, so it cannot be formatted: {}",
                                report
                                    .problems
                                    .first()
                                    .map_or(String::new(), |p| p.to_string())
                            ),
                        )
                    })?;
                let end = document.lines.position(&document.text, document.text.len());
                let edits = if formatted == document.text {
                    Vec::new()
                } else {
                    vec![TextEdit::new(
                        Range::new(Position::new(0, 0), end),
                        formatted,
                    )]
                };
                to_value(edits)
            }
            DocumentSymbolRequest::METHOD => {
                let params: lsp_types::DocumentSymbolParams = params(value, method)?;
                let (document, _) = self.document(&params.text_document.uri)?;
                to_value(DocumentSymbolResponse::Nested(navigation::symbols(
                    document,
                )))
            }
            InlayHintRequest::METHOD => {
                let params: lsp_types::InlayHintParams = params(value, method)?;
                let (document, scenes) = self.document(&params.text_document.uri)?;
                to_value(navigation::inlay_hints(document, scenes))
            }
            _ => Err(Failure::new(
                ErrorCode::MethodNotFound,
                format!("apo lsp does not answer {method}"),
            )),
        }
    }

    fn notification(&mut self, notification: Notification) {
        let Notification { method, params } = notification;
        let handled = catch_unwind(AssertUnwindSafe(|| self.notified(&method, params)));
        match handled {
            Ok(Ok(())) => {}
            Ok(Err(failure)) => self.log(MessageType::ERROR, failure.message),
            Err(_) => self.log(
                MessageType::ERROR,
                format!("apo lsp failed on {method}; the server goes on (please report this)"),
            ),
        }
    }

    fn notified(&mut self, method: &str, value: Value) -> Result<(), Failure> {
        match method {
            DidOpenTextDocument::METHOD => {
                let params: lsp_types::DidOpenTextDocumentParams = params(value, method)?;
                let document = params.text_document;
                self.workspace.open(document.uri.clone(), document.text);
                self.publish(&document.uri, Some(document.version));
            }
            DidChangeTextDocument::METHOD => {
                let params: lsp_types::DidChangeTextDocumentParams = params(value, method)?;
                let uri = params.text_document.uri;
                let changes = params.content_changes;
                self.workspace
                    .edit(&uri, |text| {
                        for change in &changes {
                            apply_change(text, change.range, &change.text);
                        }
                    })
                    .ok_or_else(|| {
                        Failure::new(
                            ErrorCode::InvalidParams,
                            format!("didChange for {}, which is not open", uri.as_str()),
                        )
                    })?;
                self.publish(&uri, Some(params.text_document.version));
            }
            DidSaveTextDocument::METHOD => {
                // The scene or its models may have changed with the file: check again.
                let params: lsp_types::DidSaveTextDocumentParams = params(value, method)?;
                let uri = params.text_document.uri;
                if self.workspace.edit(&uri, |_| {}).is_some() {
                    self.publish(&uri, None);
                }
            }
            DidCloseTextDocument::METHOD => {
                let params: lsp_types::DidCloseTextDocumentParams = params(value, method)?;
                let uri = params.text_document.uri;
                self.workspace.close(&uri);
                self.send(Notification::new(
                    PublishDiagnostics::METHOD.to_string(),
                    PublishDiagnosticsParams::new(uri, Vec::new(), None),
                ));
            }
            transport::MALFORMED => {
                let reason = value.as_str().unwrap_or("unreadable").to_string();
                return Err(Failure::new(
                    ErrorCode::ParseError,
                    format!("apo lsp skipped a message it cannot read: {reason}"),
                ));
            }
            _ => {}
        }
        Ok(())
    }

    fn publish(&self, uri: &Uri, version: Option<i32>) {
        let Some(document) = self.workspace.documents.get(uri) else {
            return;
        };
        let name = document.path.display().to_string();
        let target = diagnostics::Target {
            uri,
            name: &name,
            text: &document.text,
            lines: &document.lines,
        };
        let diagnostics = diagnostics::convert(&document.report, &target);
        self.send(Notification::new(
            PublishDiagnostics::METHOD.to_string(),
            PublishDiagnosticsParams::new(uri.clone(), diagnostics, version),
        ));
    }
}
